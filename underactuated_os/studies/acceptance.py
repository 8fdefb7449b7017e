"""The acceptance sweep: every arm, each revolute joint passive in turn, on its defaults (``uos arms``).

A row is what ``uos simulate NAME --passive J --duration 3`` runs, called in-process
(:func:`~underactuated_os.studies.tip_move.simulate_tip_move`, the command's own body), classified as

- ``converged``: the chosen active components end within 1e-4 (m or rad) of their target, measured from the
  final joint state through the coordinates, and the controller's own final error agrees;
- ``no regular choice``: a typed :class:`~underactuated_os.exceptions.NoRegularChoice` says why none of the
  advisor's choices keeps the move regular (the command exits non-zero);
- ``typed error``: another typed error (:class:`~underactuated_os.exceptions.UnderactuatedError`) stopped the run
  (the command exits non-zero; the error class and the head of its message are recorded);
- ``FAILED``: a silent wrong result: a non-finite state, an untyped error, a run that ended early, a final error
  the controller misreports, or a run that did not converge without saying so;
- ``TIMEOUT``: the row took longer than its time bound.

:func:`run_sweep` runs the rows (in a process pool for ``jobs > 1``); :func:`sweep_markdown` writes the table.
"""

from __future__ import annotations

import datetime
import signal
import subprocess
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from ..exceptions import NoRegularChoice, UnderactuatedError
from ..model import bundled_robots, erd_catalog, load_robot, movable_joint_names
from ..model.erd import ERD_DEFAULTS
from .arms import ARM_SCENARIOS
from .tip_move import CONVERGED_TOL, simulate_tip_move

__all__ = ["OUTCOMES", "AcceptanceRow", "run_row", "run_sweep", "summary_line", "sweep_arms", "sweep_markdown",
           "sweep_targets"]

OUTCOMES = ("converged", "no regular choice", "typed error", "FAILED", "TIMEOUT")
"""The outcomes of a row, in the order the summary counts them."""

DURATION_S = 3.0
"""Simulated time of every row [s] (``uos simulate ... --duration 3``)."""

TIMEOUT_S = 300.0
"""Default bound on a row's wall time [s]."""


@dataclass(frozen=True)
class AcceptanceRow:
    """One arm with one passive joint on ``uos simulate``'s defaults."""

    arm: str
    passive: str
    outcome: str
    """One of :data:`OUTCOMES`."""
    wall_s: float
    """Wall time of the row (loading, advisor, look-aheads, run) [s]."""
    choice: tuple[str, ...] = ()
    """The active components chosen (empty when no run started)."""
    rank: int = 0
    """The advisor's rank of the choice (0: none)."""
    final_error: float = float("nan")
    """Largest distance of an active component from its target at the end [m or rad] (nan: no run)."""
    error_class: str = ""
    """The class of the error that ended the row, if any."""
    message: str = ""
    """The head of its message, or why the row FAILED."""
    goal: tuple[float, ...] = ()
    """The target of the active components [m or rad] (empty when no run started)."""
    q_end: tuple[float, ...] = ()
    """The run's last configuration, shape (nq,) (empty when no run started)."""

    @property
    def ok(self) -> bool:
        """Converged, or a typed error (the command exits non-zero and says why)."""
        return self.outcome in ("converged", "no regular choice", "typed error")


def sweep_arms(include_bundled: bool = True) -> list[str]:
    """The arms of the sweep: the bundled ones, example-robot-data's arms (what ``uos list`` lists as arms) and
    its trees that have a default tip in :data:`~underactuated_os.model.erd.ERD_DEFAULTS`.
    """
    erd = [e.name for e in erd_catalog()
           if e.kind == "arm" or (e.kind == "tree" and ERD_DEFAULTS.get(e.name, {}).get("tip"))]
    return (list(bundled_robots()) if include_bundled else []) + erd


def revolute_joints(arm: str) -> list[str]:
    """The movable joints of an arm that are revolute (continuous ones included), in model order."""
    names = movable_joint_names(arm)
    robot = load_robot(arm, passive=names[:1])
    m = robot.model
    return [n for n in names if m.joints[m.getJointId(n)].shortname().startswith("JointModelR")]


def sweep_targets(arms: Iterable[str]) -> list[tuple[str, str]]:
    """(arm, joint) for every revolute joint of every arm."""
    return [(arm, j) for arm in arms for j in revolute_joints(arm)]


class _TimeLimit:
    """Raise :class:`TimeoutError` in the main thread after ``seconds`` of wall time (SIGALRM; no-op if 0)."""

    def __init__(self, seconds: float):
        self.seconds = seconds
        self.expired = False

    def _fire(self, signum, frame):
        self.expired = True
        raise TimeoutError(f"the row took longer than {self.seconds:g} s")

    def __enter__(self):
        if self.seconds > 0:
            self._saved = signal.signal(signal.SIGALRM, self._fire)
            signal.setitimer(signal.ITIMER_REAL, self.seconds)
        return self

    def __exit__(self, *exc):
        if self.seconds > 0:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, self._saved)
        return False


def _head(text: str, n: int = 160) -> str:
    """The first sentence of a message (at most n characters), on one line."""
    line = " ".join(str(text).split())
    cut = line.find(". ")
    line = line[: cut + 1] if 0 < cut < n else line
    return line if len(line) <= n else line[: n - 3] + "..."


def _refusals(e: NoRegularChoice) -> str:
    """Why the advisor's choices were refused, counted: the parenthesis of the error's first sentence."""
    head = _head(e, 400)
    start = head.find(" (")
    return f"{len(e.tried)} tried: " + (head[start + 2: head.rfind(")")] if start > 0 else head)


def run_row(arm: str, joint: str, *, duration_s: float = DURATION_S, timeout_s: float = TIMEOUT_S,
            tolerance: float = CONVERGED_TOL) -> AcceptanceRow:
    """Run ``uos simulate ARM --passive JOINT --duration duration_s`` in-process and classify it."""
    t0 = time.perf_counter()
    limit = _TimeLimit(timeout_s)

    def row(outcome: str, **kw) -> AcceptanceRow:
        return AcceptanceRow(arm, joint, outcome, time.perf_counter() - t0, **kw)

    try:
        with limit:
            robot = load_robot(arm, passive=[joint])
            move = simulate_tip_move(robot, scenario=ARM_SCENARIOS.get(arm), duration_s=duration_s)
    except TimeoutError as e:
        if not limit.expired:
            return row("FAILED", error_class=type(e).__name__, message=_head(f"untyped error: {e}"))
        return row("TIMEOUT", message=f"longer than {timeout_s:g} s")
    except NoRegularChoice as e:
        return row("no regular choice", final_error=float("nan") if e.closest is None else e.closest,
                   error_class=type(e).__name__, message=_refusals(e))
    except UnderactuatedError as e:
        log = getattr(e, "log", None)
        comps = tuple(log.active_components) if log is not None else ()
        return row("typed error", choice=comps, error_class=type(e).__name__, message=_head(e))
    except Exception as e:  # noqa: BLE001 - an untyped error is what the sweep looks for
        return row("FAILED", error_class=type(e).__name__, message=_head(f"untyped error: {e}"))
    done = dict(choice=move.active, rank=move.advised.rank if move.advised else 0,
                goal=tuple(float(g) for g in move.goal), q_end=tuple(float(x) for x in move.log.q[-1]))
    err = move.final_error
    logged = float(np.abs(move.log.error[-1]).max()) if len(move.log) else float("nan")
    if not move.finite or not np.isfinite(err):
        return row("FAILED", final_error=err, message="non-finite state, torque or error in the log", **done)
    if move.log.t[-1] < duration_s - 2 * move.log.meta.get("control_dt_s", 0.002) - 1e-9:
        return row("FAILED", final_error=err, message=f"the run ended early, at t = {move.log.t[-1]:.4f} s, "
                                                      "without an error", **done)
    if not np.isclose(logged, err, rtol=1e-6, atol=1e-9):
        return row("FAILED", final_error=err, message=f"the controller's final error {logged:.3e} differs from the "
                                                      f"state's {err:.3e}", **done)
    if err > tolerance:
        return row("FAILED", final_error=err, message=f"not converged: {err:.3e} > {tolerance:g} after {duration_s:g}"
                                                      " s, without an error", **done)
    return row("converged", final_error=err, **done)


def _row_task(args: tuple) -> AcceptanceRow:
    arm, joint, duration_s, timeout_s = args
    return run_row(arm, joint, duration_s=duration_s, timeout_s=timeout_s)


def run_sweep(targets: Sequence[tuple[str, str]], *, jobs: int = 1, duration_s: float = DURATION_S,
              timeout_s: float = TIMEOUT_S, progress: Callable[[AcceptanceRow], None] | None = None
              ) -> list[AcceptanceRow]:
    """Run the rows (in ``jobs`` worker processes when more than 1), in the order of ``targets``.

    Args:
        targets: (arm, passive joint) pairs (see :func:`sweep_targets`).
        jobs: worker processes (1: in this process).
        duration_s: simulated time of each row [s].
        timeout_s: bound on each row's wall time [s] (a ``TIMEOUT`` row beyond it; 0: none).
        progress: called with each row as it completes.
    """
    tasks = [(arm, joint, duration_s, timeout_s) for arm, joint in targets]
    rows: dict[int, AcceptanceRow] = {}
    if jobs <= 1:
        for k, task in enumerate(tasks):
            rows[k] = _row_task(task)
            if progress is not None:
                progress(rows[k])
    else:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
            futures = {pool.submit(_row_task, task): k for k, task in enumerate(tasks)}
            for f in as_completed(futures):
                k = futures[f]
                try:
                    rows[k] = f.result()
                except Exception as e:  # noqa: BLE001 - a worker that died is a failed row, not a failed sweep
                    arm, joint = targets[k]
                    rows[k] = AcceptanceRow(arm, joint, "FAILED", float("nan"), error_class=type(e).__name__,
                                            message=_head(f"the worker process failed: {e}"))
                if progress is not None:
                    progress(rows[k])
    return [rows[k] for k in range(len(tasks))]


def summary_line(rows: Sequence[AcceptanceRow]) -> str:
    """Counts per outcome, e.g. ``"115 rows: 80 converged, 20 no regular choice, ..."``."""
    counts = Counter(r.outcome for r in rows)
    return f"{len(rows)} rows: " + ", ".join(f"{counts.get(o, 0)} {o}" for o in OUTCOMES)


def source_commit() -> str:
    """The package's git commit (short hash, ``-dirty`` with uncommitted changes), or ``"unknown"``."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here, capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("-dirty" if dirty else "")


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|")


def sweep_markdown(rows: Sequence[AcceptanceRow], *, duration_s: float = DURATION_S, timeout_s: float = TIMEOUT_S,
                   commit: str | None = None, date: str | None = None, wall_s: float | None = None) -> str:
    """The sweep as a markdown document: how it was made, the summary line, the table."""
    commit = source_commit() if commit is None else commit
    date = datetime.date.today().isoformat() if date is None else date
    took = f", {wall_s:.0f} s in all" if wall_s is not None else ""
    lines = [
        "# Every arm on its defaults",
        "",
        f"Made by `uos arms` on {date} at commit `{commit}`{took}. Each row runs what "
        f"`uos simulate ARM --passive JOINT --duration {duration_s:g}` runs (no other option: the advisor chooses "
        f"the active components and the start posture). Outcomes: **converged** (the active components end within "
        f"{CONVERGED_TOL:g} m or rad of their target, measured from the final joint state), **no regular choice** "
        "(a typed `NoRegularChoice` says why none of the advisor's choices stays regular; the command exits "
        "non-zero), **typed error** (another typed error stopped the run; the command exits non-zero), **FAILED** "
        "(a non-finite state, an untyped error, or no convergence without an error), **TIMEOUT** (longer than "
        f"{timeout_s:g} s).",
        "",
        f"**{summary_line(rows)}.**",
        "",
        "| arm | passive joint | choice (active components) | final error | time [s] | outcome | error |",
        "|---|---|---|---:|---:|---|---|",
    ]
    for r in rows:
        choice = (f"#{r.rank} " if r.rank else "") + ", ".join(r.choice) if r.choice else ""
        err = f"{r.final_error:.2e}" if np.isfinite(r.final_error) else ("" if np.isnan(r.final_error) else "inf")
        why = f"{r.error_class}: {r.message}" if r.error_class else r.message
        lines.append(f"| {r.arm} | {r.passive} | {_cell(choice)} | {err} | {r.wall_s:.1f} | {r.outcome} | "
                     f"{_cell(why)} |")
    return "\n".join(lines) + "\n"
