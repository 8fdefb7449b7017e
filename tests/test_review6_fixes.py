"""Review 6's fixes: a non-finite torque ends the run in a SimulationError with its log (not numpy's LinAlgError);
the compiled plant's period refuses byte-swapped arrays on its extension path (the same bits as native ones) and
inputs of the wrong size on its ctypes path (InvalidArgument, not a broadcast or NaN); the extension's module name
covers its template (a changed template is never a stale module from the cache)."""

import numpy as np
import pytest
from support.reference_rk4 import aba_rk4_period

import underactuated_os as uos
from underactuated_os.controllers.supervisor import TrackingSupervisor
from underactuated_os.engines.compiled import build
from underactuated_os.exceptions import CompiledBackendError

pytest.importorskip("casadi", reason="the compiled plant needs CasADi (a dev dependency)")

Q3 = np.array([0.3, 0.9, -0.7])


class _NaNAt(TrackingSupervisor):
    """The tracking supervisor whose torque is NaN from ``t_nan`` on (a controller bug, a NaN reference)."""

    def __init__(self, *args, t_nan: float, **kwargs):
        super().__init__(*args, **kwargs)
        self.t_nan = t_nan

    def step(self, t, q, v, brake_engaged):
        out = super().step(t, q, v, brake_engaged)
        if t >= self.t_nan - 1e-12:
            out.tau = np.full_like(np.asarray(out.tau, dtype=float), np.nan)
        return out


def _nan_run(robot, **kwargs):
    coords = uos.Cartesian(robot, axes="xy")
    ctrl = uos.OperationalSpaceController(robot, coords, ["x"], uos.PIDGains.triple_pole(8.0))
    x0 = coords.value(Q3)[[0]]
    sup = _NaNAt(ctrl, uos.MinimumJerk(x0, x0 + 0.02, 0.3), t_nan=0.02)
    return uos.simulate(robot, sup, Q3, None, 0.06, **kwargs)


@pytest.mark.parametrize("kwargs", [{}, {"substeps": 4}, {"engine": "compiled"}],
                         ids=["automatic", "explicit", "compiled"])
def test_nan_torque_is_a_simulation_error_with_the_log(planar3_two_passive, kwargs):
    """planar3 with two passive joints, the torque NaN from t = 0.02 s: a SimulationError (no LinAlgError) at the
    period after it, naming the torque, with the log of the run so far (every logged state finite)."""
    with pytest.raises(uos.SimulationError) as info:
        _nan_run(planar3_two_passive, **kwargs)
    e = info.value
    assert not isinstance(e, uos.StiffnessError)
    msg = str(e)
    assert "t = 0.0220 s" in msg and "tau = [nan]" in msg
    assert "the torque held over the last period was not finite" in msg
    log = e.log
    assert len(log) == 11 and np.isfinite(log.q).all() and np.isfinite(log.v).all()
    assert np.isnan(log.tau[-1]).all() and np.isfinite(log.tau[:-1]).all()
    assert log.events_of("error")[-1]["error"] == "SimulationError"


@pytest.fixture(scope="module")
def plant3():
    from underactuated_os.engines.compiled import compile_plant

    robot = uos.load_robot("planar3", passive=["joint2", "joint3"])
    return robot, compile_plant(robot, 0.002, 4)


def test_byte_swapped_and_misaligned_inputs_give_the_native_bits(plant3):
    """Big-endian float64 arrays (whose numpy type is also NPY_DOUBLE) and a misaligned one: the same state as the
    native arrays, which is RK4 on pin.aba to 1e-12; before the fix the extension read the swapped bytes."""
    robot, cp = plant3
    v, tau = np.array([0.1, -0.2, 0.3]), np.array([0.5])
    ref = cp.period(Q3, v, tau)
    q1, v1 = aba_rk4_period(robot, Q3, v, robot.actuate(tau), 0.002 / 4, 4)
    np.testing.assert_allclose(ref[0], q1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref[1], v1, rtol=0, atol=1e-12)
    raw = np.zeros(3 * 8 + 1, np.uint8)
    misaligned = np.frombuffer(raw.data, dtype=np.float64, count=3, offset=1)
    misaligned[:] = Q3
    for args in ((Q3.astype(">f8"), v, tau), (Q3, v.astype(">f8"), tau.astype(">f8")), (misaligned, v, tau)):
        out = cp.period(*args)
        assert out is not None and all(np.array_equal(x, y) for x, y in zip(out, ref, strict=True))


@pytest.mark.parametrize("extension", [True, False], ids=["extension", "ctypes"])
@pytest.mark.parametrize("which,value", [("q", Q3[:1]), ("q", np.r_[Q3, 0.0]), ("q", None), ("v", [0.1]),
                                         ("tau", np.zeros(0)), ("tau", np.zeros(2)), ("tau", "abc")])
def test_wrong_size_inputs_are_refused(plant3, extension, which, value):
    """A q of one joint (broadcast to all three before the fix), None (read as NaN: 'not finite'), a torque of the
    wrong length or not a number: InvalidArgument naming the input, on the extension's path and on ctypes alone."""
    _, cp = plant3
    if not extension:
        cp = type(cp)(cp.lib_path, cp.nv, 1, None)
    args = {"q": Q3, "v": np.zeros(3), "tau": np.array([0.5])}
    args[which] = value
    with pytest.raises(uos.InvalidArgument, match=f"CompiledPlant.period {which} = "):
        cp.period(args["q"], args["v"], args["tau"])


def test_extension_name_covers_the_template(monkeypatch, tmp_path):
    """Two templates with the same source digest are two modules (before the fix both were prefix + digest, so an
    edited template loaded the stale module from the cache); the same template is the same name."""
    names = []

    def record(cc, source, name, tmp, **kw):
        names.append(name)
        assert f"PyInit_{name}" in source
        raise CompiledBackendError("recorded")

    monkeypatch.setattr(build, "build_library", record)
    for template in ("PyMODINIT_FUNC PyInit_@MOD@(void) {}", "PyMODINIT_FUNC PyInit_@MOD@(void) { }",
                     "PyMODINIT_FUNC PyInit_@MOD@(void) {}"):
        assert build.build_extension("cc", "int x;", "0123456789abcdef", tmp_path, template=template) is None
    if not names:
        pytest.skip("no Python headers: no extension is built")
    assert len(set(names)) == 2 and names[0] == names[2] and all(n.startswith("uos_ext_") for n in names)


def test_floor_sentence_says_what_was_measured():
    """The speed table's sentence on the Python plant's call floor follows the numbers (before the fix it said
    'cannot reach 50 x real time' also when the floor ran faster than 50 x, as it does at load 1): below the target
    floor it says the target is out of reach; above it, by how much the rest of the period (1/simulate - 1/floor)
    would have to shrink to fit 1/50 - 1/floor; at or over the target, that it is reached."""
    from underactuated_os.studies.bench import REAL_TIME_TARGET, floor_sentence

    assert REAL_TIME_TARGET == 50.0
    slow = floor_sentence(15.7, 24.9, 0.64)
    assert slow.startswith("The Python plant cannot reach 50 x real time here") and "24.9 x" in slow and "64 %" in slow
    quick = floor_sentence(35.3, 54.7, 0.65)
    assert "cannot" not in quick and "35.3 x" in quick and "54.7 x" in quick
    factor = (1 / 35.3 - 1 / 54.7) / (1 / 50 - 1 / 54.7)
    assert f"{factor:.1f} x shorter" in quick and f"{factor:.1f}" == "5.8"
    assert floor_sentence(52.0, 80.0, 0.65).startswith("The Python plant reaches 50 x real time here (52.0 x)")


def test_a_read_only_cache_says_how_to_fix_it(monkeypatch, tmp_path):
    """A cache directory that cannot be written: a cold build is a CompiledBackendError that names the directory
    and UOS_CACHE_DIR (before: the linker's 'cannot open output file'); a library already in it is used as it is;
    a cache path that cannot be created (a file in the way) is the same typed error (before: NotADirectoryError)."""
    monkeypatch.setenv("UOS_CACHE_DIR", str(tmp_path / "cache"))
    cc = build.compiler()
    warm = build.build_library(cc, "int uos_review6(void) { return 6; }\n", "uos_review6_warm", tmp_path)
    monkeypatch.setattr(build, "_writable", lambda d: False)
    assert build.build_library(cc, "unused", "uos_review6_warm", tmp_path) == warm
    with pytest.raises(CompiledBackendError, match="is not writable .* set UOS_CACHE_DIR to a writable directory"):
        build.build_library(cc, "int uos_review6_cold(void) { return 7; }\n", "uos_review6_cold", tmp_path)
    (tmp_path / "file").write_text("in the way")
    monkeypatch.setenv("UOS_CACHE_DIR", str(tmp_path / "file"))
    with pytest.raises(CompiledBackendError, match="cannot be created .* set UOS_CACHE_DIR"):
        build.cache_dir()


def test_a_nan_torque_s_fix_points_at_the_controller_first(planar3_two_passive):
    """A NaN torque's message names the controller's output as the first thing to check, before the singularity."""
    with pytest.raises(uos.SimulationError) as info:
        _nan_run(planar3_two_passive)
    fix = str(info.value).split("Fix: ", 1)[1]
    assert fix.startswith("find where the controller's torque became NaN or inf")
