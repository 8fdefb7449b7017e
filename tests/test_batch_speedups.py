"""The compiled batch's speed-ups, each against something independent: the angle addition that replaces the RK4
stages' sines and cosines (against ``math.sin``/``math.cos`` over random angles and steps, both sides of the
small-step bound), the generated functions that read the joints' sines and cosines (against the tape's own numpy
evaluator, and they do read them), the logs that wrap the batch's rows (equal to ``simulate``'s, with a limit
replay of plants that cross limits and plants that do not, each log owning its reference rows), and the garbage
collector's pause (restored as it was). Skipped without numba (the batch-jit extra).
"""

from __future__ import annotations

import gc
import math

import numpy as np
import pytest
from support.batch import assert_same_log, perturbed
from support.robots import edited_robot

import underactuated_os as uos
from underactuated_os.batch import simulate_batch
from underactuated_os.batch.law import BatchLaw
from underactuated_os.batch.symbolic import TapedPlants
from underactuated_os.coordinates import Cartesian

pytest.importorskip("numba")

from underactuated_os.batch import kernel_loop  # noqa: E402  (numba present)


@pytest.mark.parametrize("scale", [1e-6, 1e-3, 0.03, 0.5, 3.0])
def test_shifted_sines_and_cosines_equal_the_functions(scale):
    """sin and cos of base + d from those of base, d small (series) or not (computed): within 4e-16 of math's."""
    rng = np.random.default_rng(int(scale * 1e6))
    n = 64
    base = rng.uniform(-7.0, 7.0, n)
    new = base + rng.uniform(-scale, scale, n)
    sc = np.concatenate((np.sin(base), np.cos(base)))
    z = np.full(5 + 2 * n, np.nan)
    kernel_loop.shift_trig(z, 5, sc, base, new, n)
    assert np.abs(z[5:5 + n] - [math.sin(x) for x in new]).max() <= 4e-16
    assert np.abs(z[5 + n:] - [math.cos(x) for x in new]).max() <= 4e-16
    assert np.isnan(z[:5]).all()  # nothing else written
    exact = np.full(2 * n, np.nan)
    kernel_loop.exact_trig(exact, new, 0, n)
    np.testing.assert_array_equal(exact, np.concatenate(([math.sin(x) for x in new], [math.cos(x) for x in new])))


def _generated(source: str, name: str):
    namespace: dict = {"math": math}
    exec(source, namespace)  # noqa: S102 - the tape's own generated source, under test
    return namespace[name]


def test_generated_functions_read_the_given_sines_and_cosines(arai):
    """The plants' stage and the model as generated (sines and cosines read from z): equal to the tapes' numpy
    evaluators at random states to 1e-13; no sine or cosine computed in them; wrong given values change the output.
    """
    plants = perturbed(arai, np.random.default_rng(3), 3)
    dyn = TapedPlants(plants)
    ctrl = uos.OperationalSpaceController(arai, Cartesian(arai, axes="x"), ["x"], uos.PIDGains.triple_pole(10.0))
    model = BatchLaw(ctrl).model
    stage_src, model_src = dyn.scalar_source("stage"), model.scalar_source("model")
    assert "math.sin" not in stage_src and "math.cos" not in stage_src and "math.sin" not in model_src
    stage, terms = _generated(stage_src, "stage"), _generated(model_src, "model")
    rng = np.random.default_rng(4)
    n = arai.nv
    q, v, u = rng.uniform(-3, 3, (3, n)), rng.uniform(-2, 2, (3, n)), rng.uniform(-1, 1, (3, n))
    qdd, kin, pot = dyn.forward(q, v, u)
    M, b, p, J, bias = model.terms(q, v)
    for k in range(3):
        z = np.concatenate((q[k], v[k], u[k], dyn.param_rows[k], np.sin(q[k]), np.cos(q[k])))
        out = np.empty(n + 2)
        stage(z, out)
        np.testing.assert_allclose(out, [*qdd[k], kin[k], pot[k]], rtol=0, atol=1e-13)
        zm = np.concatenate((q[k], v[k], np.sin(q[k]), np.cos(q[k])))
        mout = np.empty(model.n_outputs)
        terms(zm, mout)
        expected = np.concatenate((M[k].ravel(), b[k], p[k], J[k].ravel(), bias[k]))
        np.testing.assert_allclose(mout, expected, rtol=0, atol=1e-13)
        z[-2 * n] += 0.1  # a wrong sine of joint 1: the stage reads it
        stage(z, out)
        assert np.abs(out[:n] - qdd[k]).max() > 1e-6


def test_logs_with_and_without_limit_crossings_equal_simulate(tmp_path):
    """Plants whose passive joint crosses its limits and plants with wide limits in one compiled batch: every log
    (rows, events, limit meta) equals its own simulate; each log owns its rows of the shared reference.
    """
    (tmp_path / "tight").mkdir()
    (tmp_path / "wide").mkdir()
    tight = edited_robot(tmp_path / "tight", "planar3", {"joint3": {"type": "revolute", "limits": (0.58, 0.62)}})
    wide = edited_robot(tmp_path / "wide", "planar3", {"joint3": {"type": "revolute", "limits": (-3.0, 3.0)}})
    ctrl = uos.OperationalSpaceController(tight, Cartesian(tight, axes="xy"), ["x", "y"],
                                          uos.PIDGains.triple_pole(10.0), dt=0.002)
    q0 = np.array([0.3, 0.8, 0.6])
    x0 = tight.frame_position(q0)[:2]
    ref = uos.Ramp(x0, [0.05, -0.03], 0.05)
    plants = perturbed(tight, np.random.default_rng(2), 2) + perturbed(wide, np.random.default_rng(5), 2)
    res = simulate_batch(plants, ctrl, q0, None, 0.12, 0.002, reference=ref, jit=True)
    assert res.rerun == {}
    for k, plant in enumerate(plants):
        assert_same_log(res.logs[k], uos.simulate(plant, ctrl, q0, None, 0.12, 0.002, reference=ref))
    assert [res.logs[k].meta["position_limit_samples"] > 0 for k in range(4)] == [True, True, False, False]
    assert not np.shares_memory(res.logs[0].x_des, res.logs[1].x_des)
    assert not np.shares_memory(res.logs[0].q, res.logs[1].q)


@pytest.mark.parametrize("enabled", [True, False])
def test_garbage_collector_is_restored(arai, enabled):
    """simulate_batch (which pauses the collector during the call) leaves it enabled or disabled as it found it."""
    q0 = np.array([0.3, 1.2])
    ctrl = uos.OperationalSpaceController(arai, Cartesian(arai, axes="x"), ["x"], uos.PIDGains.triple_pole(10.0))
    x0 = arai.frame_position(q0)[:1]
    if not enabled:
        gc.disable()
    try:
        res = simulate_batch([arai], ctrl, q0, None, 0.01, 0.002, reference=uos.Step(x0 + 0.01, initial=x0))
        assert res.errors == [None]
        assert gc.isenabled() is enabled
    finally:
        gc.enable()
