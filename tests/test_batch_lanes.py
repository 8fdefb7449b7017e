"""The compiled batch's lockstep lanes (batch/lanes.py, batch/kernel_lanes.py): the vector stage of 4 or 8 plants
computes, in every lane, the scalar stage's results bit for bit; the lockstep run gives every plant the same log
(bit for bit), reruns and errors as the one-by-one run of kernel_loop, for batch sizes that are not a multiple of
the lane count (dummy lanes) and plants that leave the batch mid-run (masked lanes); the compiled vector code is
loaded from its cache file by a fresh process. Skipped without numba.
"""

from __future__ import annotations

import ctypes
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from support.batch import LOG_FIELDS, assert_same_log, perturbed

import underactuated_os as uos
from underactuated_os.batch import simulate_batch
from underactuated_os.batch.law import BatchLaw
from underactuated_os.batch.symbolic import TapedPlants
from underactuated_os.coordinates import Cartesian, JointCoordinates, Stack
from underactuated_os.studies.robustness.scenarios import SCENARIOS

pytest.importorskip("numba")

from underactuated_os.batch import compiled, lanes  # noqa: E402  (numba present)

_FN = ctypes.CFUNCTYPE(None, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double))
UR5_Q0 = [0.04, 1.35, -1.07, 1.35, -0.56, -0.23]
UR5_JOINTS = ["wrist_1_joint", "wrist_2_joint"]


def _call(address: int, z: np.ndarray, n_out: int) -> np.ndarray:
    out = np.zeros(n_out)
    _FN(address)(z.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
    return out


def _ur5_controller():
    robot = uos.load_robot("ur5", passive=["wrist_3_joint"])
    coords = Stack(Cartesian(robot, axes="xyz"), JointCoordinates(robot, UR5_JOINTS))
    return robot, coords, uos.OperationalSpaceController(robot, coords, ["x", "y", "z", *UR5_JOINTS],
                                                         uos.PIDGains.triple_pole(10.0), dt=0.002)


def _stage_inputs(dyn: TapedPlants, rng, count: int) -> np.ndarray:
    """count stage inputs (q, v, u, parameters, sin q, cos q) of the plants of dyn, random states and torques."""
    n = dyn.n
    Z = []
    for k in range(count):
        q, v, u = rng.uniform(-2, 2, n), rng.uniform(-3, 3, n), rng.uniform(-5, 5, n)
        Z.append(np.concatenate((q, v, u, dyn.param_rows[k % len(dyn.param_rows)], np.sin(q), np.cos(q))))
    return np.array(Z)


@pytest.mark.parametrize("arm", ["arai2dof", "ur5"])
@pytest.mark.parametrize("n_lanes", [4, 8])
def test_every_lane_is_the_scalar_stage(arai, arm, n_lanes):
    """The vector stage against the generated scalar cfunc, each lane on its own plant and state: equal bits."""
    if arm == "ur5":
        robot, _, ctrl = _ur5_controller()
    else:
        robot, ctrl = arai, uos.OperationalSpaceController(arai, Cartesian(arai, axes="x"), ["x"],
                                                           uos.PIDGains.triple_pole(10.0), dt=0.002)
    dyn = TapedPlants(perturbed(robot, np.random.default_rng(11), n_lanes))
    scalar = compiled.kernel_module(dyn, BatchLaw(ctrl)).plant_stage.address
    vector = lanes.lanes_stage(dyn, compiled.cache_dir(), n_lanes)
    n_out = dyn.n + 2
    for seed in range(3):
        Z = _stage_inputs(dyn, np.random.default_rng(seed), n_lanes)
        out = _call(vector, np.ascontiguousarray(Z.T), n_out * n_lanes).reshape(n_out, n_lanes)
        for lane in range(n_lanes):
            expected = _call(scalar, np.ascontiguousarray(Z[lane]), n_out)
            assert np.array_equal(out[:, lane], expected), (lane, out[:, lane] - expected)
        qdd, kinetic, potential = dyn.forward(Z[:, :dyn.n], Z[:, dyn.n:2 * dyn.n], Z[:, 2 * dyn.n:3 * dyn.n])
        np.testing.assert_allclose(out[:dyn.n].T, qdd, rtol=1e-9, atol=1e-9)  # the numpy tape: round-off only
        np.testing.assert_allclose(out[dyn.n], kinetic, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(out[dyn.n + 1], potential, rtol=1e-12, atol=1e-12)


def _runs(monkeypatch, widths, *args, **kwargs):
    results = {}
    for width in widths:
        monkeypatch.setattr(lanes, "LANES", width)
        results[width] = simulate_batch(*args, jit=True, **kwargs)
    return results


def _assert_identical(results, n_plants: int):
    one = results[1]
    for width, res in results.items():
        assert res.rerun == one.rerun, width
        for k in range(n_plants):
            assert type(res.errors[k]) is type(one.errors[k]), (width, k)
            for f in LOG_FIELDS:
                assert np.array_equal(getattr(res.logs[k], f), getattr(one.logs[k], f)), (width, k, f)


def test_lockstep_arai_dummy_and_masked_lanes(arai, monkeypatch):
    """Seven plants (one group of 4 and one of 3 live lanes + a dummy at width 4; 7 of 8 at width 8), sensors with
    their own seeds, an encoder, a saturating torque limit, and two plants (lanes 2 and 5) whose reference crosses
    the dynamic singularity: they leave the run mid-way (masked lanes) and are rerun; the others' logs, bit for
    bit those of the one-by-one run, and simulate's to 1e-9.
    """
    coords = Cartesian(arai, axes="xy")
    ctrl = uos.OperationalSpaceController(arai, coords, ["y"], uos.PIDGains.triple_pole(10.0), dt=0.002,
                                          singularity_threshold=0.05)
    _, q0 = SCENARIOS["step"].setup(arai.copy(), "nominal")
    plants = perturbed(arai, np.random.default_rng(12), 7, size=0.1)
    refs = [uos.Step([0.4 if k in (2, 5) else 0.02 + 0.005 * k], initial=[0.0]) for k in range(7)]
    sensors = [None, uos.Sensor(position_noise_std=1e-4, seed=3), None, uos.Sensor(counts_per_rev=4096), None,
               uos.Sensor(velocity_noise_std=1e-3, seed=4), None]
    limits = [None, None, None, None, 0.5, None, None]
    q0s = np.array([q0 + 0.002 * k for k in range(7)])
    results = _runs(monkeypatch, (1, 4, 8), plants, ctrl, q0s, None, 0.4, 0.002, reference=refs, sensor=sensors,
                    torque_limit=limits)
    _assert_identical(results, 7)
    res = results[4]
    assert set(res.rerun) == {2, 5} and res.logs[4].saturated.any()
    for k in (0, 3, 6):
        log = uos.simulate(plants[k], ctrl, q0s[k], None, 0.4, 0.002, reference=refs[k], sensor=sensors[k],
                           torque_limit=limits[k])
        assert_same_log(res.logs[k], log)


def test_lockstep_ur5_five_plants(monkeypatch):
    """The 6-DOF arm, five plants (a dummy lane at width 4, three at width 8), own references and sensors."""
    robot, coords, ctrl = _ur5_controller()
    q0 = np.array(UR5_Q0)
    x0 = coords.evaluate(q0, np.zeros(6)).value[list(ctrl.active_rows)]
    plants = perturbed(robot, np.random.default_rng(13), 5, size=0.2)
    refs = [uos.Step(x0 + [0.01 - 0.002 * k, 0, 0.001 * k, 0, 0], initial=x0) for k in range(5)]
    sensors = [None, uos.Sensor(position_noise_std=1e-5, seed=1), None, None, uos.Sensor(velocity_noise_std=1e-4)]
    results = _runs(monkeypatch, (1, 4, 8), plants, ctrl, np.broadcast_to(q0, (5, 6)), None, 0.05, 0.002,
                    reference=refs, sensor=sensors)
    _assert_identical(results, 5)
    assert results[8].rerun == {}
    assert_same_log(results[8].logs[3], uos.simulate(plants[3], ctrl, q0, None, 0.05, 0.002, reference=refs[3]))


def test_fresh_process_loads_the_cached_vector_code(arai, tmp_path):
    """The vector library is written to the cache directory; a fresh process loads it (no compile) and computes
    the same bits.
    """
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    script = textwrap.dedent("""
        import sys, ctypes
        import numpy as np
        import underactuated_os as uos
        from underactuated_os.batch import compiled, lanes
        from underactuated_os.batch.symbolic import TapedPlants
        robot = uos.load_robot("arai2dof")
        dyn = TapedPlants([robot] * 4)
        address = lanes.lanes_stage(dyn, compiled.cache_dir(), 4)
        q = np.array([0.3, -0.7, 0.1, 0.2, 1.1, 0.5, -0.4, 0.9])
        n = 2
        rows = [np.concatenate((q[2 * k:2 * k + 2], [0.1 * k, -0.2], [0.5, -0.5], dyn.param_rows[k],
                                np.sin(q[2 * k:2 * k + 2]), np.cos(q[2 * k:2 * k + 2]))) for k in range(4)]
        z = np.ascontiguousarray(np.array(rows).T)
        out = np.zeros(4 * (n + 2))
        P = ctypes.POINTER(ctypes.c_double)
        ctypes.CFUNCTYPE(None, P, P)(address)(z.ctypes.data_as(P), out.ctypes.data_as(P))
        print(out.tobytes().hex())
    """)
    first = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
    cached = list((tmp_path / "underactuated_os" / "batch").glob("uos_lanes_*.pkl"))
    assert len(cached) == 1
    written = cached[0].stat().st_mtime_ns
    again = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
    assert cached[0].stat().st_mtime_ns == written  # loaded, not compiled and written again
    assert again.stdout == first.stdout and len(first.stdout.strip()) == 2 * 8 * 16
