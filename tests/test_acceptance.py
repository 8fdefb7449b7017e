"""The acceptance sweep (issue 14 item 7): ``uos simulate NAME --passive J --duration 3`` on its defaults either
converges or exits non-zero with a typed error saying why no regular choice exists; ``uos arms`` writes the table.

A fast subset runs by default (a bundled arm, ur5, the continuous-joint kinova, a row refused with
``NoRegularChoice``); the whole sweep is ``@pytest.mark.slow`` (``pytest -m slow``, or ``make arms``).
"""

from __future__ import annotations

import copy
import time

import numpy as np
import pinocchio as pin
import pytest
from support.closed_forms import arai_xy

import underactuated_os as uos
from underactuated_os.cli.main import main
from underactuated_os.studies import acceptance
from underactuated_os.studies.acceptance import (
    AcceptanceRow,
    run_row,
    run_sweep,
    summary_line,
    sweep_arms,
    sweep_markdown,
    sweep_targets,
)
from underactuated_os.studies.tip_move import CONVERGED_TOL, TipMove

FAST_ROWS = {
    ("arai2dof", "joint2"): "converged",  # bundled, planar: polar components about the shoulder
    ("ur5", "elbow_joint"): "converged",
    ("kinova", "j2s6s200_joint_1"): "converged",  # a continuous joint (nq = nv + 3) made passive
    ("kinova", "j2s6s200_joint_2"): "no regular choice",  # the shoulder carries the arm: every choice turns singular
}


@pytest.fixture(scope="module")
def fast_rows() -> dict[tuple[str, str], AcceptanceRow]:
    rows = run_sweep(list(FAST_ROWS), jobs=1)
    return {(r.arm, r.passive): r for r in rows}


def _component(robot: uos.Robot, name: str, q: np.ndarray) -> float:
    """A component of the advisor's sets at q, computed with Pinocchio directly (not through coordinates)."""
    m, d = robot.model, robot.model.createData()
    if name in ("x", "y", "z"):
        pin.framesForwardKinematics(m, d, q)
        return float(d.oMf[m.getFrameId(robot.tip)].translation["xyz".index(name)])
    joint = m.joints[m.getJointId(name)]
    if joint.nq == 2:  # continuous: (cos, sin)
        return float(np.arctan2(q[joint.idx_q + 1], q[joint.idx_q]))
    return float(q[joint.idx_q])


@pytest.mark.parametrize("case", list(FAST_ROWS), ids=lambda c: f"{c[0]}-{c[1]}")
def test_fast_rows_converge_or_refuse_with_a_typed_error(fast_rows, case):
    row = fast_rows[case]
    assert row.ok and row.outcome not in ("FAILED", "TIMEOUT"), row
    assert row.outcome == FAST_ROWS[case], row
    if row.outcome == "converged":
        assert row.final_error <= CONVERGED_TOL and len(row.choice) >= 1 and row.error_class == ""
    else:
        assert row.error_class == "NoRegularChoice" and "tried" in row.message and not row.choice


@pytest.mark.parametrize("case", [c for c, o in FAST_ROWS.items() if o == "converged" and c[0] != "arai2dof"],
                         ids=lambda c: f"{c[0]}-{c[1]}")
def test_converged_rows_are_at_their_target_by_forward_kinematics(fast_rows, case):
    """The final state, through Pinocchio's forward kinematics, puts every active component within 1e-4 of its
    target: the sweep's 'converged' is not the controller's word for it."""
    row = fast_rows[case]
    robot = uos.load_robot(case[0], passive=[case[1]])
    q = np.array(row.q_end)
    assert q.shape == (robot.nq,) and np.isfinite(q).all()
    for name, goal in zip(row.choice, row.goal, strict=True):
        diff = _component(robot, name, q) - goal
        if name not in ("x", "y", "z"):
            diff = (diff + np.pi) % (2 * np.pi) - np.pi
        assert abs(diff) <= CONVERGED_TOL, (name, diff)


def test_bundled_row_is_at_its_target_by_the_closed_form(fast_rows):
    """arai2dof with joint2 passive: the polar component chosen, from eq. (37)'s tip position."""
    row = fast_rows[("arai2dof", "joint2")]
    x, y = arai_xy(np.array(row.q_end))
    value = {"r": np.hypot(x, y), "phi": np.arctan2(y, x), "x": x, "y": y}
    for name, goal in zip(row.choice, row.goal, strict=True):
        assert abs(value[name] - goal) <= CONVERGED_TOL, (name, value[name], goal)


def test_the_cli_runs_the_rows_code(tmp_path, capsys, fast_rows):
    """`uos simulate ur5 --passive elbow_joint --duration 3` makes the sweep row's choice and ends where it does;
    the refused row exits 2 (the passive joints are the caller's to change) with the typed error's reason."""
    row = fast_rows[("ur5", "elbow_joint")]
    assert main(["simulate", "ur5", "--passive", "elbow_joint", "--duration", "3", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert f"advisor's choice #{row.rank} " in out
    log = uos.SimulationLog.load(tmp_path / "simulate.npz")
    assert tuple(log.active_components) == row.choice
    np.testing.assert_allclose(log.q[-1], row.q_end, rtol=0, atol=1e-12)

    assert main(["simulate", "kinova", "--passive", "j2s6s200_joint_2", "--duration", "3", "--out",
                 str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "No regular choice for kinova with passive joints ['j2s6s200_joint_2']" in err
    assert "Choose other passive joints" in err


def test_no_regular_choice_names_the_field_the_value_and_the_fix():
    e = uos.NoRegularChoice("arm", ["j2"], [(("x", "y"), "dynamic", "meets a dynamic singularity at t = 0.5 s"),
                                           (("x", "j1"), "unsettled", "stays regular but ends 3e-04 from its target"),
                                           (("y", "j1"), "dynamic", "meets a dynamic singularity at t = 0.2 s")],
                            closest=3e-4, tolerance=1e-4, duration_s=3.0)
    assert isinstance(e, uos.UnderactuatedError) and isinstance(e, ValueError)
    assert e.counts() == {"dynamic": 2, "unsettled": 1}
    text = str(e)
    assert "passive joints ['j2']" in text and "2 meet a dynamic singularity, 1 stay regular but do not settle" in text
    assert "3.00e-04" in text and "within 0.0001 of its target in 3 s" in text
    assert "[x, j1] stays regular" in text and "--active and --q0" in text


# ----------------------------------------------------------------------------- the classifier
@pytest.fixture(scope="module")
def held_run(arai):
    """(coordinates, q, log) of arai2dof held still for 3 s (joint2 passive, x active)."""
    coords = uos.Cartesian(arai, axes="x")
    q = np.array([0.3, 1.2])
    ctrl = uos.OperationalSpaceController(arai, coords, ["x"], uos.PIDGains.triple_pole(10.0))
    return coords, q, uos.simulate(arai, ctrl, q, None, 3.0, reference=uos.Constant(coords.value(q)))


def _fake_move(robot, held, *, error: float = 0.0, nan: bool = False, stop_at: float | None = None,
               misreport: float = 0.0) -> TipMove:
    """A TipMove (what simulate_tip_move returns) of a run held at q, its target ``error`` away along x."""
    coords, q, run = held
    log = copy.deepcopy(run)
    log.q[:] = q
    log.error[:] = 0.0
    log.error[-1, 0] = -error + misreport
    if nan:
        log.q[-1, 0] = np.nan
    if stop_at is not None:
        log.truncated(int(round(stop_at / 0.002)) + 1)
        log.error[-1, 0] = -error
    goal = coords.value(q) + error
    return TipMove(robot, coords, ("x",), np.array([0]), q, goal, log, "pinocchio")


@pytest.mark.parametrize("kind, expected", [
    ({}, "converged"),
    ({"error": 3e-4}, "FAILED"),  # not converged and no error raised
    ({"nan": True}, "FAILED"),  # a non-finite state
    ({"stop_at": 1.0}, "FAILED"),  # ended early without an error
    ({"error": 5e-5, "misreport": 1e-3}, "FAILED"),  # the controller's error disagrees with the state's
])
def test_classifier_flags_silent_wrong_results(monkeypatch, arai, held_run, kind, expected):
    move = _fake_move(arai, held_run, **kind)
    monkeypatch.setattr(acceptance, "simulate_tip_move", lambda robot, **kw: move)
    row = run_row("arai2dof", "joint2")
    assert row.outcome == expected, row
    assert row.ok == (expected == "converged")


@pytest.mark.parametrize("exc, expected", [
    (ValueError("plain"), "FAILED"),  # untyped
    (FloatingPointError("overflow"), "FAILED"),
    (uos.SimulationError("diverged"), "typed error"),
    (uos.NoRegularChoice("arai2dof", ["joint2"], [(("x",), "dynamic", "meets a dynamic singularity")]),
     "no regular choice"),
])
def test_classifier_by_error(monkeypatch, exc, expected):
    def raise_(robot, **kw):
        raise exc

    monkeypatch.setattr(acceptance, "simulate_tip_move", raise_)
    row = run_row("arai2dof", "joint2")
    assert row.outcome == expected and row.error_class == type(exc).__name__


def test_a_row_over_its_time_bound_is_a_timeout(monkeypatch):
    def slow(robot, **kw):
        time.sleep(5.0)

    monkeypatch.setattr(acceptance, "simulate_tip_move", slow)
    t0 = time.perf_counter()
    row = run_row("arai2dof", "joint2", timeout_s=0.3)
    assert row.outcome == "TIMEOUT" and time.perf_counter() - t0 < 2.0 and not row.ok


# ----------------------------------------------------------------------------- targets, table, command
def test_targets_are_every_listed_arm_and_each_revolute_joint():
    arms = sweep_arms()
    listed = [e.name for e in uos.model.erd_catalog() if e.kind == "arm"]
    assert arms[:3] == list(uos.bundled_robots()) and set(listed) <= set(arms)
    targets = sweep_targets(["ur5", "kinova", "planar3"])
    assert [j for a, j in targets if a == "ur5"] == list(uos.model.movable_joint_names("ur5"))
    assert len([1 for a, _ in targets if a == "kinova"]) == 6 and len([1 for a, _ in targets if a == "planar3"]) == 3


def test_markdown_table_and_summary():
    rows = [AcceptanceRow("a", "j1", "converged", 1.25, ("x", "y"), 2, 3.2e-6),
            AcceptanceRow("a", "j2", "no regular choice", 0.5, error_class="NoRegularChoice", message="6 tried: x|y"),
            AcceptanceRow("b", "j1", "FAILED", 2.0, ("x",), 1, 2e-3, message="not converged")]
    text = sweep_markdown(rows, commit="abc1234", date="2026-01-02", wall_s=3.7)
    assert summary_line(rows) == "3 rows: 1 converged, 1 no regular choice, 0 typed error, 1 FAILED, 0 TIMEOUT"
    assert "`abc1234`" in text and "2026-01-02" in text and f"**{summary_line(rows)}.**" in text
    table = [ln for ln in text.splitlines() if ln.startswith("| ") and not ln.startswith("| arm")]
    assert len(table) == 3
    assert table[0] == "| a | j1 | #2 x, y | 3.20e-06 | 1.2 | converged |  |"
    assert "6 tried: x\\|y" in table[1] and table[1].count(" | ") == 6  # the pipe is escaped


def test_cli_arms_writes_the_table_with_a_pool(tmp_path, capsys):
    out = tmp_path / "docs" / "arms.md"
    assert main(["arms", "--arm", "arai2dof", "--jobs", "2", "--out", str(out)]) == 0
    text = out.read_text()
    assert "2 rows: 2 converged, 0 no regular choice, 0 typed error, 0 FAILED, 0 TIMEOUT" in text
    assert "| arai2dof | joint1 |" in text and "| arai2dof | joint2 |" in text
    assert not [p for p in out.parent.iterdir() if p.name != "arms.md"]  # atomic: no temporary left
    assert main(["arms"]) == 2  # neither --all nor --arm


@pytest.mark.slow
def test_every_arm_converges_or_refuses_with_a_typed_error():
    """The whole table (`uos arms --all`, ~3 min on 2 cores): no FAILED or TIMEOUT row."""
    rows = run_sweep(sweep_targets(sweep_arms()), jobs=2)
    bad = [r for r in rows if not r.ok or r.outcome == "typed error"]
    assert not bad, "\n".join(f"{r.arm} {r.passive}: {r.outcome} {r.error_class} {r.message}" for r in bad)
