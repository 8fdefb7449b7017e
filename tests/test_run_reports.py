"""Runs that explain themselves (issue 18, item 3): every policy event on one line in mm, mm/s, rad; files named
after the run; one unit convention on the console; progress lines only on a terminal.
"""

from __future__ import annotations

import datetime as dt
import io
import re

import numpy as np
import pytest
from support.controllers import START

import underactuated_os as uos
from underactuated_os.cli.main import main
from underactuated_os.progress import progress_bar, progress_enabled, set_quiet
from underactuated_os.simulation import component_unit, event_lines, run_name
from underactuated_os.simulation.report import describe_event, format_component
from underactuated_os.studies.paper.experiments import ELBOW_GUESS


@pytest.fixture(scope="module")
def braked_run(arai):
    """The paper's arm tracking y up at 0.6 m/s into y's singular set, with the 'brake' policy."""
    q0 = uos.inverse_kinematics(uos.Cartesian(arai), START, ELBOW_GUESS)
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"], uos.PIDGains.triple_pole(10.0))
    return uos.simulate(arai, ctrl, q0, None, 1.0, reference=uos.Ramp([0.0], 0.6, 0.8, fall=False),
                        policy="brake", torque_limit=np.inf)


def test_every_policy_event_is_one_line_in_mm(arai, braked_run):
    log = braked_run
    lines = event_lines(log)
    assert len(lines) == len(log.events)  # one line per logged event, in order
    sing = log.events_of("singularity")[0]
    line = next(x for x in lines if "dynamic singularity" in x)
    assert line.startswith(f"t = {sing['t']:.4f} s: ") and "policy 'brake' engages the brakes" in line
    measure, threshold = map(float, re.search(r"measure ([0-9.e+-]+) < threshold ([0-9.e+-]+)", line).groups())
    assert measure == pytest.approx(sing["measure"], rel=0.06) and measure < threshold
    # the active component's state there, from the joint angles by forward kinematics (not from the log's p)
    k = int(np.searchsorted(log.t, sing["t"] - 1e-9))
    y_mm = arai.frame_position(log.q[k])[1] * 1e3
    rate_mm_s = (arai.frame_position(log.q[k])[1] - arai.frame_position(log.q[k - 1])[1]) / (log.t[k] - log.t[k - 1])
    y_shown, rate_shown = map(float, re.search(r"y = ([0-9.-]+) mm at ([0-9.-]+) mm/s", line).groups())
    assert y_shown == pytest.approx(y_mm, abs=0.06) and rate_shown == pytest.approx(rate_mm_s * 1e3, abs=0.06)
    assert 100 < y_shown < 250 and 300 < rate_shown < 900  # ~0.6 m/s up, near the singular set
    engaged = next(x for x in lines if "brakes engaged" in x)
    t_engaged = float(re.match(r"t = ([0-9.]+) s", engaged).group(1))
    assert t_engaged == pytest.approx(log.events_of("brake")[0]["t"], abs=1e-4) and t_engaged >= sing["t"]
    assert not any(re.search(r"\d m\b|\[m\]", x) for x in lines)  # lengths are never in bare metres


def test_event_kinds_without_a_log():
    assert describe_event({"t": 0.5, "kind": "switch", "from": ["y"], "to": ["x"]}) == (
        "t = 0.5000 s: switch of the active components from [y] to [x]")
    assert describe_event({"t": 1.0, "kind": "stop", "reason": "lambda > 1"}) == "t = 1.0000 s: stop: lambda > 1"
    assert "falls back to 'brake'" in describe_event({"t": 0.1, "kind": "fallback", "policy": "brake",
                                                      "from": "switch", "reason": "no regular set"})
    assert describe_event({"t": 0.2, "kind": "brake", "engaged": False}) == "t = 0.2000 s: brakes released"


def test_units_of_components():
    assert [component_unit(n) for n in ("x", "y", "z", "r", "s", "d", "h")] == ["mm"] * 7
    assert [component_unit(n) for n in ("phi", "joint1", "roll", "rx")] == ["rad"] * 4
    assert component_unit("xaxis_y") == ""
    assert format_component("x", 0.4, -0.012) == "x = 400.0 mm at -12.0 mm/s"
    assert format_component("phi", 1.5, 0.25) == "phi = 1.5000 rad at 0.2500 rad/s"


def test_run_name():
    when = dt.datetime(2026, 12, 15, 3, 15, 0, tzinfo=dt.timezone.utc)
    assert run_name("simulate", "arai2dof", ["joint2"], when) == "simulate-arai2dof-passive-joint2-20261215T031500"
    assert run_name("simulate", "my arm/v2", ["j 1", "j2"], when) == (
        "simulate-my_arm_v2-passive-j_1-j2-20261215T031500")
    assert run_name("simulate", "a", [], when) == "simulate-a-passive-none-20261215T031500"


def test_simulate_names_its_files_after_the_run_and_prints_events_in_mm(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    args = ["simulate", "arai2dof", "--active", "y", "--q0", "-0.84", "1.68", "--policy", "brake", "--step", "0.2",
            "--duration", "0.6"]
    assert main(args) == 0
    out = capsys.readouterr().out
    files = sorted(p.name for p in (tmp_path / "results" / "simulate").iterdir())
    assert len(files) == 3 and all(re.fullmatch(r"simulate-arai2dof-passive-joint2-\d{8}T\d{6}\.(csv|npz|png)", f)
                                   for f in files), files
    stem = files[0].rsplit(".", 1)[0]
    log = uos.SimulationLog.load(tmp_path / "results" / "simulate" / f"{stem}.npz")
    assert log.events_of("singularity") and log.events_of("brake")  # kept in the log
    printed = [x for x in out.splitlines() if x.startswith("t = ")]
    assert printed == event_lines(log, ("singularity", "brake", "switch", "switch_back", "fallback", "stop", "limit",
                                        "error"))
    assert any("policy 'brake' engages the brakes" in x for x in printed)
    summary = next(x for x in out.splitlines() if "final error" in x)
    err_mm = float(re.search(r"final error y ([0-9.e+-]+) mm", summary).group(1))
    assert err_mm == pytest.approx(abs(log.error[-1, 0]) * 1e3, rel=1e-2)
    assert "N m" in summary and "uos view" in out
    # a second run never overwrites the first; --out DIR keeps one stable name
    assert main(["simulate", "planar3", "--duration", "0.1", "--q0", "-0.4", "1.8", "0.7", "--active", "x", "y",
                 "--out", str(tmp_path / "fixed")]) == 0
    assert sorted(p.name for p in (tmp_path / "fixed").iterdir()) == ["simulate.csv", "simulate.npz", "simulate.png"]


def test_reproduce_prints_lengths_in_mm(tmp_path, capsys):
    assert main(["reproduce", "--only", "fig6a", "--out", str(tmp_path)]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("fig6a"))
    assert re.search(r"steady error [0-9.e+-]+ mm \(paper [0-9.]+ mm\)", line), line
    assert "N m" in line and not re.search(r"\d m\b", line)


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_only_on_a_terminal_and_not_quiet(monkeypatch):
    monkeypatch.delenv("UOS_QUIET", raising=False)
    assert progress_enabled(_Terminal()) and not progress_enabled(io.StringIO())
    set_quiet(True)
    try:
        assert not progress_enabled(_Terminal())
    finally:
        set_quiet(False)
    monkeypatch.setenv("UOS_QUIET", "1")
    assert not progress_enabled(_Terminal())
    # under pytest stderr is no terminal: the bar is not drawn, and printing through it is a plain print
    with progress_bar(3, "steps") as bar:
        assert not bar.shown
        bar.advance()
        bar.update(2, 3)
