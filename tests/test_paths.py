"""Paths, path coordinates and path tracking (Sec. III-IV): maps against finite differences, tracking, prediction."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import underactuated_os as uos
from underactuated_os.controllers.path_tracking import (
    PathTrackingController,
    initial_speed_for,
    minimum_initial_speed,
    velocity_along_path,
)
from underactuated_os.coordinates.path import PathCoordinates
from underactuated_os.paths import ArcPath, CompositePath, CurvePath, LinePath
from underactuated_os.studies.paper.paths import ELBOW, VERTICAL_ELBOW, path_paths, run_path_experiment


def _c(u):
    return np.array([0.3 + 0.1 * np.cos(u), 0.2 * np.sin(u) + 0.05 * u**2])


def _curve(exact: bool = True):
    if not exact:
        return CurvePath(_c, (0.0, 2.0))
    return CurvePath(_c, (0.0, 2.0), d1=lambda u: np.array([-0.1 * np.sin(u), 0.2 * np.cos(u) + 0.1 * u]),
                     d2=lambda u: np.array([-0.1 * np.cos(u), -0.2 * np.sin(u) + 0.1]),
                     d3=lambda u: np.array([0.1 * np.sin(u), -0.2 * np.cos(u)]))


def test_curve_default_derivatives_match_exact():
    exact, fd = _curve(True), _curve(False)
    assert fd.length == pytest.approx(exact.length, rel=1e-12)
    for s in np.linspace(0.01, exact.length - 0.01, 7):
        for a, b in zip(exact.frame(s), fd.frame(s), strict=True):
            np.testing.assert_allclose(b, a, atol=1e-7)


def _helix():
    return CurvePath(lambda u: np.array([0.3 * np.cos(u), 0.3 * np.sin(u), 0.05 * u + 0.02 * u**2]), (0.0, 2.5),
                     d1=lambda u: np.array([-0.3 * np.sin(u), 0.3 * np.cos(u), 0.05 + 0.04 * u]),
                     d2=lambda u: np.array([-0.3 * np.cos(u), -0.3 * np.sin(u), 0.04]),
                     d3=lambda u: np.array([0.3 * np.sin(u), -0.3 * np.cos(u), 0.0]))


def test_spatial_curve_frame_is_rotation_minimizing():
    P = _helix()
    h = 1e-6
    for s in np.linspace(0.05, P.length - 0.05, 9):
        c, t, N, k, dk = P.frame(s)
        np.testing.assert_allclose(N @ N.T, np.eye(2), atol=1e-12)
        np.testing.assert_allclose(N @ t, 0.0, atol=1e-12)
        dN = (P.frame(s + h)[2] - P.frame(s - h)[2]) / (2 * h)
        np.testing.assert_allclose(dN, -k[:, None] * t[None, :], atol=1e-7)  # n_i' = -k_i t: no twist
        dt = (P.frame(s + h)[1] - P.frame(s - h)[1]) / (2 * h)
        np.testing.assert_allclose(dt, k @ N, atol=1e-7)  # t' = sum k_i n_i


PATHS = {
    "line2d": LinePath([0.4, 0.0], [0.4, 0.3]),
    "line3d": LinePath([0.0, 0.0, 0.1], [0.3, 0.2, 0.4]),
    "arc_ccw": ArcPath([0.0, 0.0], 0.4, 0.0, 1.2),
    "arc_cw": ArcPath([0.1, 0.2], 0.3, 1.0, -2.0),
    "arc3d": ArcPath([0.0, 0.0, 0.2], 0.3, 0.5, 1.5, axis=[0.2, 0.1, 1.0]),
    "curve": _curve(),
    "curve3d": _helix(),
    "composite": path_paths()["composite"],
}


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


@pytest.mark.parametrize("name", ["line2d", "arc_ccw", "composite", "curve"])
def test_path_coordinates_of_the_arm(arai, name):
    """J = J1^-1 J2 and Jdot v of eq. (17) against finite differences, at arm states near the path."""
    P = PATHS[name]
    pc = PathCoordinates(arai, P)
    cart = uos.Cartesian(arai)
    rng = np.random.default_rng(31)
    h = 1e-6
    for _ in range(10):
        p = np.array([rng.uniform(-0.01, 0.01), rng.uniform(0.1, 0.9) * P.length])
        q = uos.inverse_kinematics(cart, P.to_operational(p), ELBOW)
        v = rng.uniform(-2, 2, 2)
        pc.reset_hint()
        st = pc.evaluate(q, v)
        np.testing.assert_allclose(st.value, p, atol=1e-10)
        fdJ = np.column_stack([(pc.value(pin.integrate(arai.model, q, h * e)) -
                                pc.value(pin.integrate(arai.model, q, -h * e))) / (2 * h) for e in np.eye(2)])
        np.testing.assert_allclose(st.jacobian, fdJ, atol=1e-6)
        fdb = (pc.jacobian(pin.integrate(arai.model, q, h * v)) - pc.jacobian(pin.integrate(arai.model, q, -h * v))
               ) @ v / (2 * h)
        np.testing.assert_allclose(st.bias, fdb, atol=1e-5)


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


def test_line_tracking_deviation_and_prediction(arai):
    """Fig. 10(a): below 0.05 mm without noise; eq. (24) predicts end speed and travel time within 1 %."""
    entry, log, tr = run_path_experiment(arai, path_paths()["line"], speed=0.7, q_guess=ELBOW)
    assert entry["max_deviation_m"] < 0.05e-3
    assert entry["stop"].startswith("lambda > 1")
    assert entry["end_speed_m_s"] == pytest.approx(entry["predicted_end_speed_m_s"], rel=0.01)
    assert entry["travel_time_s"] == pytest.approx(entry["predicted_travel_time_s"], rel=0.01)
    assert log.events_of("stop")[0]["t"] == pytest.approx(0.3 + entry["travel_time_s"], abs=0.003)


def test_arc_and_composite_tracking(arai):
    for name, limit in (("arc", 0.05e-3), ("composite", 0.2e-3)):
        entry, _, _ = run_path_experiment(arai, path_paths()[name], speed=0.7, q_guess=ELBOW)
        assert entry["max_deviation_m"] < limit, name
        assert entry["end_speed_m_s"] == pytest.approx(entry["predicted_end_speed_m_s"], rel=0.01)
        assert entry["travel_time_s"] == pytest.approx(entry["predicted_travel_time_s"], rel=0.01)


def test_off_path_start_converges(arai):
    entry, log, _ = run_path_experiment(arai, path_paths()["arc"], speed=0.7, offset=0.01, q_guess=ELBOW,
                                        predict=False)
    rel = log.t >= 0.3
    assert abs(log.p[rel, 0][0]) == pytest.approx(0.01, abs=1e-6)
    assert entry["final_deviation_m"] < 1e-5


def test_minimum_initial_speed_vertical2():
    r = uos.load_robot("vertical2")
    path = path_paths()["vertical_line"]
    tr = PathTrackingController(r, path, axes="xz")
    q_rel = tr.release_configuration(None, VERTICAL_ELBOW)
    vmin = minimum_initial_speed(tr, q_guess=q_rel)
    assert vmin > 0.5  # gravity decelerates the tip: g(s) < 0
    below = velocity_along_path(tr, 0.98 * vmin, q_guess=q_rel)
    above = velocity_along_path(tr, 1.02 * vmin, q_guess=q_rel)
    assert not below.reached_end and below.s_reversal < path.length
    assert above.reached_end and above.end_speed > 0
    entry, log, _ = run_path_experiment(r, path, speed=0.95 * vmin, q_guess=VERTICAL_ELBOW, axes="xz", duration=3.0)
    assert entry["stop"].startswith("lambda < 0")
    assert np.nanmax(log.p[log.t >= 0.3, -1]) == pytest.approx(entry["predicted_reversal_s_m"], rel=0.01)
    # backward integration gives back the speed that produced a given end speed
    v_end = above.end_speed
    assert initial_speed_for(tr, path.length, v_end, q_guess=q_rel) == pytest.approx(1.02 * vmin, rel=1e-6)


def test_horizontal_arm_needs_no_minimum_speed(arai):
    tr = PathTrackingController(arai, path_paths()["line"])
    assert minimum_initial_speed(tr, q_guess=ELBOW, steps=50) == 0.0  # no gravity: g(s) = 0


def test_f_g_decomposition(arai):
    """Without passive friction s'' = f(s) s'^2 + g(s) (eq. (25)) exactly."""
    r = uos.load_robot("vertical2")
    tr = PathTrackingController(r, path_paths()["vertical_line"], axes="xz")
    q = tr.release_configuration(None, VERTICAL_ELBOW)
    f, g, q = tr.f_g(0.05, q)
    for sd in (0.3, 1.7):
        a, _ = tr.path_acceleration(0.05, sd, q)
        assert a == pytest.approx(f * sd**2 + g, rel=1e-9, abs=1e-12)


def test_unreachable_start_refused(arai):
    # a line leaving (0.4, 0) along x: with the elbow locked the tip can only move along y there
    tr = PathTrackingController(arai, LinePath([0.4, 0.0], [0.5, 0.0]))
    with pytest.raises(uos.PathError, match="cannot be produced with the passive joints"):
        tr.plan_launch(0.5, 0.3, q_guess=ELBOW)
    far = PathTrackingController(arai, LinePath([0.8, 0.0], [0.8, 0.2]))
    with pytest.raises(uos.PathError, match="out of reach"):
        far.plan_launch(0.5, 0.3, q_guess=ELBOW)


def test_path_controller_needs_matching_motors():
    r = uos.load_robot("planar3")  # two motors, a planar path has one normal component
    with pytest.raises(uos.CoordinateError, match="motors"):
        PathTrackingController(r, LinePath([0.4, 0.0], [0.4, 0.2]))


def test_spatial_path_tracking_under_gravity():
    """A 3-joint spatial arm (ur5 with its wrist locked, passive elbow) keeps its tip on a line in space."""
    r = uos.load_robot("ur5", lock=["wrist_1_joint", "wrist_2_joint", "wrist_3_joint"], passive=["elbow_joint"])
    c = uos.Cartesian(r, axes="xyz")
    q = np.array([0.3, -1.0, 1.2])
    start = c.value(q)
    # the start direction must be one the locked arm can produce: the shoulder-lift column of the Jacobian
    d = c.jacobian(q)[:, 1] / np.linalg.norm(c.jacobian(q)[:, 1])
    entry, log, _ = run_path_experiment(r, LinePath(start, start + 0.2 * d), speed=0.5, q_guess=q, axes="xyz",
                                        predict=False, duration=2.0)
    assert entry["max_deviation_m"] < 0.1e-3
    assert entry["stop"].startswith("lambda > 1")
    assert log.component_names == ["d1", "d2", "s"]


def test_path_hint_does_not_leak_into_a_new_run(arai):
    """A long arc (sweep > pi): predicting first, then simulating, starts the run at s = 0, not a period away."""
    arc = ArcPath((0.0, 0.0), 0.4, 0.0, 1.2 * np.pi)
    tr = PathTrackingController(arai, arc)
    launch = tr.plan_launch(0.7, 0.3, q_guess=ELBOW)
    sup = tr.supervisor(launch)
    velocity_along_path(tr, 0.7, q_guess=launch.q_release, steps=40)
    log = uos.simulate(arai, sup, launch.q_start, None, 0.6)
    rel = log.t >= 0.3
    assert abs(log.p[rel, -1][0]) < 1e-3
    assert not log.events_of("stop")
