"""The extended-Jacobian law of eq. (30)-(35) (controllers/extended_jacobian.py): independent of the auxiliary
coordinates, and its default auxiliary."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import underactuated_os as uos
from underactuated_os.controllers.extended_jacobian import ExtendedJacobianController
from underactuated_os.paths import LinePath

_LINE = LinePath((0.5, 0.0), (0.5, 0.3))


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(angles=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
       speeds=st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3),
       c=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
       task=st.sampled_from(["path", "cartesian"]), xdd=st.floats(-5.0, 5.0))
def test_eq35_independent_of_z(planar3_two_passive, angles, speeds, c, task, xdd):
    """Eq. (35) with any valid auxiliary z equals the z-free square-system law (to 1e-9)."""
    r = planar3_two_passive
    q, v = np.array(angles), np.array(speeds)
    c = np.array(c)
    assume(np.linalg.norm(c) > 0.1)
    # z = c . theta (a random linear combination of the joint angles), with its exact Jacobian
    z = uos.FunctionCoordinates(r, ["z"], lambda qq: [c @ qq], jacobian_fn=lambda qq: c[None, :],
                                bias_fn=lambda qq, vv: [0.0])
    if task == "path":
        coords = uos.PathCoordinates(r, _LINE)
        try:
            coords.value(q)
        except uos.PathError:
            assume(False)
        aux = z
    else:
        coords = uos.Cartesian(r, axes="x")
        aux = uos.Stack(uos.Cartesian(r, axes="y"), z)
    active = [coords.names[0]]
    free = uos.OperationalSpaceController(r, coords, active, uos.PIDGains(), singularity_threshold=0.0)
    assume(min(free.measures(q)) > 1e-2)
    ext = ExtendedJacobianController(r, coords, active, aux, gains=uos.PIDGains(), singularity_threshold=0.0)
    J = ext.coords.jacobian(q)
    rows = np.linalg.norm(J, axis=1)
    assume(rows.min() > 1e-6 and np.linalg.svd(J / rows[:, None], compute_uv=False)[-1] > 1e-2)
    x = coords.value(q)[free.active_rows]
    tau_free = free.command(q, v, x, coords.evaluate(q, v).velocity[free.active_rows], [xdd]).tau
    tau_35 = ext.command(q, v, x, coords.evaluate(q, v).velocity[free.active_rows], [xdd]).tau
    np.testing.assert_allclose(tau_35, tau_free, rtol=0, atol=1e-9 * max(1.0, np.abs(tau_free).max()))


def test_extended_default_auxiliary_is_passive_joint_angle(planar3_two_passive):
    p3 = planar3_two_passive
    ext = ExtendedJacobianController(p3, uos.PathCoordinates(p3, _LINE), ["d"])
    assert ext.coords.names == ("d", "s", "joint3")
    with pytest.raises(uos.CoordinateError, match="equal"):
        ExtendedJacobianController(p3, uos.PathCoordinates(p3, _LINE), ["d"],
                                   uos.JointCoordinates(p3, ["joint2", "joint3"]))
