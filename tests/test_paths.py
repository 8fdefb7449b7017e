"""Desired paths (paths/): their maps against finite differences, arc length, frames, and bad paths."""

from __future__ import annotations

import numpy as np
import pytest
from support.paths import PATHS, curve, helix

import underactuated_os as uos
from underactuated_os.paths import ArcPath, CompositePath, LinePath


def test_curve_default_derivatives_match_exact():
    exact, fd = curve(True), curve(False)
    assert fd.length == pytest.approx(exact.length, rel=1e-12)
    for s in np.linspace(0.01, exact.length - 0.01, 7):
        for a, b in zip(exact.frame(s), fd.frame(s), strict=True):
            np.testing.assert_allclose(b, a, atol=1e-7)


def test_spatial_curve_frame_is_rotation_minimizing():
    P = helix()
    h = 1e-6
    for s in np.linspace(0.05, P.length - 0.05, 9):
        c, t, N, k, dk = P.frame(s)
        np.testing.assert_allclose(N @ N.T, np.eye(2), atol=1e-12)
        np.testing.assert_allclose(N @ t, 0.0, atol=1e-12)
        dN = (P.frame(s + h)[2] - P.frame(s - h)[2]) / (2 * h)
        np.testing.assert_allclose(dN, -k[:, None] * t[None, :], atol=1e-7)  # n_i' = -k_i t: no twist
        dt = (P.frame(s + h)[1] - P.frame(s - h)[1]) / (2 * h)
        np.testing.assert_allclose(dt, k @ N, atol=1e-7)  # t' = sum k_i n_i


@pytest.mark.parametrize("name", list(PATHS))
def test_path_maps_finite_differences(name):
    P = PATHS[name]
    rng = np.random.default_rng(30)
    h = 1e-6
    for _ in range(20):
        p = np.concatenate((rng.uniform(-0.02, 0.02, P.dim - 1), [rng.uniform(0.05, 0.95) * P.length]))
        pd = rng.normal(size=P.dim)
        J1 = P.jacobian(p)
        fd = np.column_stack([(P.to_operational(p + h * e) - P.to_operational(p - h * e)) / (2 * h)
                              for e in np.eye(P.dim)])
        np.testing.assert_allclose(J1, fd, atol=1e-8)
        fd2 = (P.jacobian(p + h * pd) - P.jacobian(p - h * pd)) @ pd / (2 * h)
        np.testing.assert_allclose(P.second_order(p, pd), fd2, atol=1e-8 * max(1.0, np.abs(fd2).max()))
        np.testing.assert_allclose(P.from_operational(P.to_operational(p), s_hint=p[-1]), p, atol=1e-10)
        np.testing.assert_allclose(P.from_operational(P.to_operational(p)), p, atol=1e-10)  # without a hint
    # s is arc length: the tangent has unit length and the sampled polyline has the path's length
    pts = P.sample(4001)
    assert np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)) == pytest.approx(P.length, rel=1e-6)
    assert np.linalg.norm(P.tangent(0.3 * P.length)) == pytest.approx(1.0, abs=1e-12)


def test_arc_is_polar_coordinates():
    """For the arc about the first axis the path coordinates are the paper's polar ones (eq. (39)), up to d = R - r."""
    arc = ArcPath([0.0, 0.0], 0.4, 0.0, np.pi / 3)
    q = np.array([0.41 * np.cos(0.5), 0.41 * np.sin(0.5)])
    d, s = arc.from_operational(q)
    assert d == pytest.approx(0.4 - 0.41, abs=1e-14)
    assert s == pytest.approx(0.4 * 0.5, abs=1e-14)


def test_bad_paths():
    with pytest.raises(uos.PathError, match="zero-length"):
        LinePath([0.1, 0.2], [0.1, 0.2])
    with pytest.raises(uos.PathError, match="zero-length"):
        ArcPath([0, 0], 0.3, 0.0, 0.0)
    with pytest.raises(uos.PathError, match="tangents differ"):
        CompositePath([LinePath([0, 0], [0, 1]), LinePath([0, 1], [1, 1])])
    with pytest.raises(uos.PathError, match="starts"):
        CompositePath([LinePath([0, 0], [0, 1]), LinePath([0, 1.5], [0, 2])])
    # far outside an arc (its convex side) still has path coordinates: d = R - rho
    d, _ = ArcPath([0, 0], 0.3, 0.0, 1.0).from_operational([0.7, 0.1])
    assert d == pytest.approx(0.3 - np.hypot(0.7, 0.1), abs=1e-14)
    with pytest.raises(uos.PathError, match="centre"):
        ArcPath([0, 0], 0.3, 0.0, 1.0).from_operational([0.0, 0.0])
    with pytest.raises(uos.PathError, match="beyond the ends"):
        LinePath([0, 0], [0, 1]).from_operational([0.0, 5.0])
