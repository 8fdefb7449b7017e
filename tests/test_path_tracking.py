"""Path tracking (controllers/path_tracking.py, Sec. III-IV): deviation from the path, the speed prediction of
eq. (24)-(25), launches onto the path, refusals."""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.controllers.path_tracking import (
    PathTrackingController,
    initial_speed_for,
    minimum_initial_speed,
    velocity_along_path,
)
from underactuated_os.paths import ArcPath, LinePath
from underactuated_os.studies.paper.paths import ELBOW, VERTICAL_ELBOW, path_paths, run_path_experiment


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


def test_planar3_two_passive_tracks_line_and_arc(planar3_two_passive):
    from underactuated_os.studies.paper.paths import PLANAR3_GUESS, path_paths, run_path_experiment

    for key in ("planar3_line", "planar3_arc"):
        entry, log, _ = run_path_experiment(planar3_two_passive, path_paths()[key], speed=0.5, q_guess=PLANAR3_GUESS,
                                            predict=False, duration=4.0)
        assert entry["max_deviation_m"] < 0.05e-3, key
        assert entry["stop"].startswith("lambda > 1"), key
        assert np.ptp(log.q[:, 1]) > 0.05 and np.ptp(log.q[:, 2]) > 0.05  # both passive joints move
