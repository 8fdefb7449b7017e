"""Dynamic and kinematic singularity measures and maps (singularity.py; Sec. II-D, V-C; Spangelo et al.)."""

from __future__ import annotations

import numpy as np
import pytest
from support.closed_forms import arai_J, arai_M

import underactuated_os as uos
from underactuated_os.singularity import singularity_measures


def _closed_form(q, active):
    """det([J_x; M_p]) = det(M_p H_p) det(J) from eq. (36)-(38), with x the active component."""
    M, J = arai_M(q), arai_J(q)
    return np.linalg.det(np.vstack([J[1 if active == "y" else 0], M[1]]))


@pytest.mark.parametrize("active", ["y", "x"])
def test_measure_matches_closed_form_pointwise(arai, active):
    c = uos.Cartesian(arai)
    rng = np.random.default_rng(20)
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, 2)
        if abs(np.sin(q[1])) < 1e-3:
            continue
        M, J = arai_M(q), arai_J(q)
        row = J[[1] if active == "y" else [0]]
        n = np.array([row[0, 1], -row[0, 0]])  # the null motion of the active component
        expected = abs(M[1] @ n) / (np.linalg.norm(M[1]) * np.linalg.norm(n))
        assert uos.dynamic_singularity(arai, c, [active], q) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("active", ["y", "x"])
def test_map_sign_changes_fall_on_closed_form_curve(arai, active):
    th = np.linspace(-np.pi, np.pi, 201)
    m = uos.singularity_map(arai, uos.Cartesian(arai), [active], {"joint1": th, "joint2": th}, signed=True)
    f = np.array([[_closed_form(np.array([a, b]), active) for b in th] for a in th])
    changes = 0
    for axis in (0, 1):
        sm = np.diff(np.sign(m), axis=axis) != 0
        sf = np.diff(np.sign(f), axis=axis) != 0
        # away from the stretched/folded arm (theta2 = 0, pi: J singular) the two sets of crossings coincide
        keep = np.abs(np.sin(th))[None, :] > 0.05 if axis == 0 else (np.abs(np.sin(th[:-1])) > 0.05)[None, :]
        # grid points exactly on the curve (f = 0 up to round-off) have no defined sign
        tiny = np.abs(f) < 1e-12
        keep = keep & ~(tiny[1:] | tiny[:-1] if axis == 0 else tiny[:, 1:] | tiny[:, :-1])
        np.testing.assert_array_equal(sm & keep, sf & keep)
        changes += int((sm & keep).sum())
    assert changes > 100  # the curves are really there


def test_fast_map_equals_pointwise(arai, planar3):
    th1 = np.linspace(-3, 3, 7)
    th2 = np.linspace(-2.5, 2.5, 9)
    for coords, active in ((uos.Cartesian(arai), ["y"]), (uos.Polar(arai), ["phi"]), (uos.Cartesian(arai, axes="x"),
                                                                                        ["x"])):
        m = uos.singularity_map(arai, coords, active, {"joint1": th1, "joint2": th2})
        for i, a in enumerate(th1):
            for j, b in enumerate(th2):
                assert m[i, j] == pytest.approx(uos.dynamic_singularity(arai, coords, active, np.array([a, b])),
                                                abs=1e-12)
    # a grid that does not sweep the first joint takes the generic path
    r = planar3
    g = {"joint2": th2, "joint3": th1}
    m = uos.singularity_map(r, uos.Cartesian(r), ["x", "y"], g, q_fixed=[0.3, 0, 0])
    assert m[2, 3] == pytest.approx(uos.dynamic_singularity(r, uos.Cartesian(r), ["x", "y"],
                                                            np.array([0.3, th2[2], th1[3]])), abs=1e-12)


def test_two_passive_measure_is_smallest_singular_value(planar3_two_passive):
    r = planar3_two_passive
    c = uos.Cartesian(r)
    q = np.array([0.2, 0.9, -0.5])
    J_x = c.jacobian(q)[[0]]
    M_p = r.terms(q, np.zeros(3)).M_p
    _, _, Vt = np.linalg.svd(J_x)
    N = Vt[1:].T
    C = (M_p / np.linalg.norm(M_p, axis=1)[:, None]) @ N
    assert singularity_measures(J_x, M_p)[1] == pytest.approx(np.linalg.svd(C, compute_uv=False)[-1], abs=1e-14)


@pytest.mark.parametrize("name,passive", [("ur5", ["elbow_joint"]), ("panda", ["panda_joint4"])])
def test_scaled_jacobian_band(name, passive):
    """Scaled by the reach, the largest singular value stays in a narrow band over 10 000 configurations."""
    r = uos.load_robot(name, passive=passive)
    L_reach = r.reach()
    rng = np.random.default_rng(21)
    smax = np.empty(10_000)
    for k in range(smax.size):
        q = r.configuration(rng.uniform(-np.pi, np.pi, r.nv))
        smax[k] = uos.kinematic_conditioning(uos.scaled_jacobian(r, q, reach=L_reach))[0]
    lo, hi = smax.min(), smax.max()
    print(f"{name}: reach {L_reach:.3f} m, largest singular value of the scaled Jacobian in [{lo:.3f}, {hi:.3f}]")
    assert 1.0 <= lo and hi <= 2.2
    assert hi / lo < 1.35


def test_damped_pinv():
    rng = np.random.default_rng(22)
    J = rng.normal(size=(3, 5))
    np.testing.assert_allclose(uos.damped_pinv(J, epsilon=1e-3), np.linalg.pinv(J), atol=1e-12)
    U, _, Vt = np.linalg.svd(J, full_matrices=False)
    Js = U @ np.diag([1.0, 0.5, 1e-8]) @ Vt  # nearly singular
    P = uos.damped_pinv(Js, epsilon=0.05, lambda_max=0.05)
    assert np.linalg.norm(P, 2) <= 1 / (2 * 0.05) + 1e-9
    assert np.linalg.norm(np.linalg.pinv(Js), 2) > 1e7
