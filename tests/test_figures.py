"""The figures of logs (viz/figures): written atomically; axes with one quantity and its unit, time axes shared from
t = 0, active and passive in distinct colours with a legend, the nominal run overlaid, policy events marked, exact
zeros not drawn on log axes, the plane of motion chosen from the log, the minimum-speed result in one figure."""

from __future__ import annotations

import dataclasses

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import underactuated_os as uos  # noqa: E402
from underactuated_os.paths import LinePath  # noqa: E402
from underactuated_os.studies.paper.experiments import (  # noqa: E402
    max_deviation_text,
    setup_experiment,
    travel_time_text,
)
from underactuated_os.studies.paper.paths import VERTICAL_ELBOW, path_paths, run_path_experiment  # noqa: E402
from underactuated_os.viz.figures import (  # noqa: E402
    SpeedRun,
    choose_plane,
    event_marks,
    minimum_speed_figure,
    path_figure,
    plot_response,
    response_figure,
    stick_figure,
    tip_positions,
    unit_of,
)
from underactuated_os.viz.figures.style import ACTIVE, PASSIVE  # noqa: E402


@pytest.fixture(scope="module")
def step_pair():
    """0.6 s of Fig. 6(a) and of the same run with the unmodeled 0.5 kg payload, and the plant of each."""
    nominal = setup_experiment("fig6a")
    payload = setup_experiment("payload6a")
    return nominal.simulate(duration=0.6), payload.simulate(duration=0.6), nominal.plant, payload.plant


@pytest.fixture(scope="module")
def line_run(arai):
    """0.6 s of Fig. 10(a): braked launch, release at 0.3 s, tracking of the line (stops at lambda > 1 or at the
    end)."""
    entry, log, tracker = run_path_experiment(arai, path_paths()["line"], speed=0.7, duration=0.6)
    return entry, log, tracker


@pytest.fixture(scope="module")
def vertical_runs(vertical2):
    """The vertical line straight up against gravity below (2.4 m/s) and above (2.65 m/s) its minimum initial
    speed (2.525 m/s)."""
    path = LinePath((0.4, 0.0), (0.4, 0.15))
    out = []
    for speed in (2.4, 2.65):
        entry, log, _ = run_path_experiment(vertical2, path, speed=speed, q_guess=VERTICAL_ELBOW, axes="xz",
                                            duration=0.6)
        out.append((speed, entry, log))
    return path, out


def _time_axes(fig):
    """The axes whose shared x axis is labelled time."""
    return [ax for ax in fig.axes if any(a.get_xlabel() == "time [s]" for a in ax.get_shared_x_axes().get_siblings(ax))]


def _labels(fig) -> list[str]:
    return [t for ax in fig.axes for t in ax.get_legend_handles_labels()[1]]


def _line(fig, label: str):
    for ax in fig.axes:
        for line in ax.get_lines():
            if line.get_label() == label:
                return ax, line
    raise AssertionError(f"no line labelled {label!r} in {_labels(fig)}")


def test_response_figure_units_shared_time_colours_and_nominal(step_pair):
    nominal, payload, _, plant = step_pair
    fig = response_figure(payload, nominal=nominal, nominal_label="nominal run (no payload)", robot=plant)
    time_axes = _time_axes(fig)
    assert len(time_axes) == 5  # active, passive, joints, error, torque
    for ax in time_axes:
        assert ax.get_xlim() == pytest.approx((0.0, payload.t[-1]))
        assert ax.get_shared_x_axes().joined(ax, time_axes[0])
        label = ax.get_ylabel()
        assert label.count("[") == 1 and "m or rad" not in label  # one quantity, one unit per axis
    units = [ax.get_ylabel().split("[")[1].rstrip("]") for ax in time_axes]
    assert units == ["mm", "mm", "rad", "mm", "N m"]
    assert time_axes[-1].get_xlabel() == "time [s]"
    _, y = _line(fig, "y (active)")
    _, x = _line(fig, "x (passive)")
    _, j2 = _line(fig, "joint2 (passive joint)")
    assert mcolors.to_hex(y.get_color()) == mcolors.to_hex(ACTIVE)
    assert mcolors.to_hex(x.get_color()) == mcolors.to_hex(PASSIVE) == mcolors.to_hex(j2.get_color())
    np.testing.assert_allclose(y.get_ydata(), payload.component("y") * 1e3, rtol=0, atol=1e-12)
    np.testing.assert_allclose(j2.get_ydata(), payload.q[:, 1], rtol=0, atol=1e-15)
    # the nominal run is overlaid on the payload run, and their gap on the passive component is measured
    labels = _labels(fig)
    assert labels.count("nominal run (no payload)") >= 4
    gap = np.abs(payload.component("x") - nominal.component("x")).max() * 1e3
    assert f"x leaves the nominal run by up to {gap:.3g} mm" in labels
    assert "y reference" in labels
    plt.close(fig)


def test_error_axis_leaves_out_exact_zeros_and_labels_radians(step_pair):
    nominal = step_pair[0]
    err = nominal.error.copy()
    err[:50] = 0.0
    log = dataclasses.replace(nominal, error=err)
    fig = response_figure(log)
    ax, line = _line(fig, "|y_d - y|")
    y = np.asarray(line.get_ydata(), dtype=float)
    assert ax.get_yscale() == "log"
    assert np.isnan(y[:50]).all() and np.nanmin(y) > 0
    plt.close(fig)
    # a joint as the active component: its error and its value are in rad, the tip path from the robot
    robot = uos.load_robot("arai2dof")
    ctrl = uos.OperationalSpaceController(robot, uos.JointCoordinates(robot, ["joint1"]), ["joint1"],
                                          uos.PIDGains.triple_pole(10.0))
    q0 = nominal.q[0]
    run = uos.simulate(robot, ctrl, q0, None, 0.2, reference=uos.Step([q0[0] + 0.1], initial=[q0[0]]))
    fig = response_figure(run, robot=robot)
    ylabels = [a.get_ylabel() for a in fig.axes]
    assert "error |x_d - x|\n[rad]" in ylabels and "active component\n[rad]" in ylabels
    assert not any("[mm]" in lab and "error" in lab for lab in ylabels)
    plt.close(fig)


def test_policy_events_are_marked_with_a_legend_entry(step_pair):
    nominal = step_pair[0]
    events = [{"t": 0.1, "kind": "brake", "engaged": True}, {"t": 0.2, "kind": "singularity", "policy": "brake"},
              {"t": 0.3, "kind": "brake", "engaged": False}, {"t": 0.4, "kind": "switch", "to": ["x"]},
              {"t": 0.5, "kind": "stop", "reason": "end"}, {"t": 0.45, "kind": "mode", "mode": "operational"}]
    log = dataclasses.replace(nominal, events=events)
    assert [k for _, k in event_marks(log)] == ["brake_engaged", "singularity", "brake_released", "switch", "stop"]
    fig = response_figure(log)
    labels = _labels(fig)
    for text in ("brake engaged", "brake released", "near a dynamic singularity", "switch of the active components",
                 "stop"):
        assert labels.count(text) == 1, text  # one legend entry per kind, on the top axis
    for ax in _time_axes(fig):
        xs = sorted(float(line.get_xdata()[0]) for line in ax.get_lines()
                    if len(set(np.atleast_1d(line.get_xdata()))) == 1 and len(line.get_xdata()) == 2)
        assert xs == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.5])
    plt.close(fig)
    fig = response_figure(nominal)  # no events: no marks
    assert not {"brake engaged", "stop"} & set(_labels(fig))
    plt.close(fig)


def test_figures_are_written_atomically(step_pair, tmp_path, monkeypatch):
    nominal = step_pair[0]
    out = plot_response(nominal, tmp_path / "a.png", title="t")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]

    def broken(self, fname, **kwargs):
        with open(fname, "wb") as f:
            f.write(b"\x89PNG-half")
        raise OSError("disk full")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", broken)
    with pytest.raises(OSError, match="disk full"):
        plot_response(nominal, tmp_path / "b.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]  # no half file, no temporary


def test_path_figure_zoom_deviation_in_mm_arm_drawings_and_events(line_run):
    entry, log, tracker = line_run
    pts = tracker.path.sample(100)
    fig = path_figure(log, pts, robot=tracker.robot, prediction=entry["_prediction"], t_release=0.3)
    arm_ax = fig.axes[0]
    assert (arm_ax.get_xlabel(), arm_ax.get_ylabel()) == ("x [m]", "y [m]")
    (x0, x1), (y0, y1) = arm_ax.get_xlim(), arm_ax.get_ylim()
    arm = tip_positions(tracker.robot, log)
    assert x0 > -0.05 and x1 < 0.45 and y0 > -0.35 and y1 < 0.35  # framed on the motion, no empty spans
    assert x0 <= pts[:, 0].min() and x1 >= pts[:, 0].max() and y0 <= min(pts[:, 1].min(), arm[:, 1].min())
    labels = _labels(fig)
    assert any(lab.startswith("arm from release") for lab in labels) and "desired path" in labels
    assert sum(1 for line in arm_ax.get_lines() if line.get_linestyle() == "-" and len(line.get_xdata()) == 3) >= 5
    dev_ax, dev = _line(fig, "d (normal offset from the path)")
    assert dev_ax.get_ylabel().endswith("[mm]")
    rel = log.t >= 0.3 - 1e-12
    np.testing.assert_allclose(np.asarray(dev.get_ydata())[rel], log.p[rel, 0] * 1e3, rtol=0, atol=1e-12)
    assert np.isnan(np.asarray(dev.get_ydata())[~rel]).all()
    assert any(lab.startswith("max |deviation| after release") for lab in labels)
    time_axes = fig.axes[1:]
    assert len(time_axes) == 3
    for ax in time_axes:
        assert ax.get_xlim()[0] == 0.0 and ax.get_shared_x_axes().joined(ax, time_axes[0])
    assert "brake released" in labels and "passive brake on" in labels
    speed_ax, _ = _line(fig, "simulated")
    assert speed_ax.get_ylim()[0] == 0.0 and "predicted, eq. (24)" in labels
    plt.close(fig)
    fig = path_figure(log, pts, robot=tracker.robot, t_release=0.3, transient_s=0.2)
    assert any(lab.startswith("max |deviation| after the 0.2 s start-up transient") for lab in _labels(fig))
    plt.close(fig)


def test_the_plane_of_motion_is_chosen_from_the_log(vertical_runs, vertical2, step_pair):
    _, runs = vertical_runs
    log = runs[1][2]
    tips = tip_positions(vertical2, log)
    assert choose_plane(tips) == (0, 2)  # vertical2 moves in x-z
    assert np.ptp(tips[:, 1]) < 1e-12 < np.ptp(tips[:, 2])
    fig = path_figure(log, np.column_stack([np.full(5, 0.4), np.zeros(5), np.linspace(0, 0.15, 5)]),
                      robot=vertical2, t_release=0.3)
    assert (fig.axes[0].get_xlabel(), fig.axes[0].get_ylabel()) == ("x [m]", "z [m]")
    plt.close(fig)
    fig = response_figure(log, robot=vertical2)
    tip_ax = [a for a in fig.axes if a.get_xlabel().startswith("tip")][0]
    assert (tip_ax.get_xlabel(), tip_ax.get_ylabel()) == ("tip x [mm]", "tip z [mm]")
    plt.close(fig)
    fig = stick_figure(vertical2, log)
    assert (fig.axes[0].get_xlabel(), fig.axes[0].get_ylabel()) == ("x [m]", "z [m]")
    plt.close(fig)
    # the horizontal arm: x-y
    nominal, _, plant, _ = step_pair
    assert choose_plane(tip_positions(plant, nominal)) == (0, 1)


def test_minimum_speed_in_one_figure_without_negative_speed(vertical_runs):
    path, runs = vertical_runs
    speed_runs = [SpeedRun(f"{v:.3f} m/s", log, 0.3, e["_prediction"], e.get("_reversal")) for v, e, log in runs]
    below = runs[0][2]
    assert np.nanmax(below.p[:, -1]) < path.length  # the slow run reverses before the end
    fig = minimum_speed_figure(speed_runs, path_length_m=path.length, minimum_speed_m_s=2.525)
    speed_ax = fig.axes[0]
    assert speed_ax.get_ylim()[0] == 0.0 and speed_ax.get_ylabel() == "speed along the path [m/s]"
    for line in speed_ax.get_lines():
        y = np.asarray(line.get_ydata(), dtype=float)
        assert (y[np.isfinite(y)] >= 0).all()
    labels = _labels(fig)
    assert any(lab.startswith("reverses at s = ") and "predicted" in lab for lab in labels)
    assert "2.400 m/s: does not arrive: reverses" in labels and "2.650 m/s: reaches the end" in labels
    assert "end of the path (s = 150 mm)" in labels
    texts = [t.get_text() for ax in fig.axes for t in ax.texts] + labels + [fig.get_suptitle()]
    assert not any("inf" in t for t in texts)
    assert all(ax.get_legend() is not None for ax in fig.axes)  # every mark is explained in a legend
    plt.close(fig)


def test_units_from_names_and_the_summary_text():
    log = uos.SimulationLog(*(np.zeros(1) for _ in range(11)), joint_names=["joint1", "slide"])
    assert unit_of("x").label == "mm" and unit_of("d").label == "mm" and unit_of("s").label == "mm"
    assert unit_of("roll").label == "rad" and unit_of("joint1", log).label == "rad"
    assert unit_of("slide", log, prismatic={"slide"}).label == "mm" and unit_of("xaxis_x").label == "-"
    assert travel_time_text(float("inf")) == "did not arrive" and travel_time_text(0.5) == "0.5 s"
    fig11 = {"max_deviation_m": 0.01, "max_deviation_after_0.5s_m": 1.256e-3, "initial_offset_m": 0.01,
             "transient_s": 0.5}
    assert max_deviation_text(fig11) == "1.26 mm after the 0.5 s start-up transient (starts 10 mm off the path)"
    assert max_deviation_text({"max_deviation_m": 7.85e-6, "initial_offset_m": 0.0}) == "0.00785 mm"


def test_path_figure_overlays_a_nominal_run(line_run, arai):
    entry, log, tracker = line_run
    heavier = uos.load_robot("arai2dof", payload=uos.Payload(0.5, frame="tip"))
    _, other, _ = run_path_experiment(heavier, path_paths()["line"], speed=0.7, duration=0.4, predict=False)
    fig = path_figure(other, tracker.path.sample(50), robot=heavier, t_release=0.3, nominal=log,
                      nominal_label="nominal run (no payload)")
    assert _labels(fig).count("nominal run (no payload)") == 4  # tip, deviation, speed, torque
    _, tau = [(ax, line) for ax in fig.axes for line in ax.get_lines()
              if line.get_label() == "nominal run (no payload)"][-1]
    np.testing.assert_allclose(tau.get_ydata(), log.tau[:, 0], rtol=0, atol=0)
    assert tau.get_linestyle() == "--"
    plt.close(fig)
    fig = response_figure(log, robot=arai, plane=(0, 2))  # the plane can be given
    tip_ax = [a for a in fig.axes if a.get_xlabel().startswith("tip")][0]
    assert (tip_ax.get_xlabel(), tip_ax.get_ylabel()) == ("tip x [mm]", "tip z [mm]")
    plt.close(fig)
