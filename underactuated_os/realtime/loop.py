"""The real-time control loop: a controller or supervisor against an :class:`~.interface.ArmInterface` at a fixed
period, with its timing recorded and every fault ending in the safe state.

Each period k starts at the absolute deadline ``t0 + k * period_s`` of the loop's clock (the monotonic clock: no
drift however long the run; a period that ends after the next deadline is an overrun, and the deadlines it
missed are skipped, not caught up). In a period: read the sample, check it (:class:`~.safety.SensorWatchdog`),
the arm's faults and the joint limits, run the supervisor step of
:func:`~underactuated_os.simulation.simulator.control_step` (the same step, torque limit and log row as
:func:`~underactuated_os.simulation.simulate`), write the torque. The log is a
:class:`~underactuated_os.simulation.SimulationLog` with the timing in ``meta["timing"]``
(:class:`~.timing.TimingStats`).

The safe state, at the end of every run (``reason`` "completed" when nothing went wrong): zero torque written,
the brakes engaged (where the arm has them), the reason logged (an event ``kind: "safe_stop"`` and
``meta["stop_reason"]``), the log written atomically when a path is given. Faults: a controller exception, a
dynamic singularity under the ``"raise"`` policy (the other policies brake or switch, as in ``simulate``), a
kinematic singularity, the torque limit crossed (unless ``saturate``), a velocity or position limit crossed,
stale, frozen or non-monotonic sensor data, too many overruns, SIGINT or SIGTERM, an arm fault.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..checks import check_choice, check_int, check_number
from ..controllers.supervisor import start_run
from ..exceptions import DynamicSingularityError, KinematicSingularityError
from ..simulation.limits import LimitMonitor, effort_limits
from ..simulation.log import SimulationLog
from ..simulation.simulator import control_step, prepare_run
from .clock import MonotonicClock
from .interface import ArmInterface
from .safety import SensorWatchdog, StopSignals, limit_reason, realtime_priority
from .timing import TimingStats

__all__ = ["COMPLETED", "ControlLoop", "LoopResult"]

COMPLETED = "completed"
"""The stop reason of a run that reached its end (or its supervisor's stop) without a fault."""


@dataclass
class LoopResult:
    """What a run of :class:`ControlLoop` ended with.

    Attributes:
        log: the run's log (``meta["timing"]``, ``meta["stop_reason"]``, ``meta["safe_state"]``).
        reason: why it stopped (:data:`COMPLETED`, or the fault).
        fault: whether it stopped on a fault.
        safe: whether the safe state was commanded (zero torque written, brakes engaged where modeled).
        path: the log's ``.npz`` when it was written.
    """

    log: SimulationLog
    reason: str
    fault: bool
    safe: bool
    path: Path | None = None

    @property
    def exit_code(self) -> int:
        """0 for a completed run, 1 for a fault (the process's exit status)."""
        return 1 if self.fault else 0


class ControlLoop:
    """Run ``controller`` against ``arm`` at a fixed period.

    Args:
        arm: the arm's :class:`~.interface.ArmInterface`.
        controller: an :class:`~underactuated_os.controllers.OperationalSpaceController` (with ``reference``) or a
            supervisor, as for :func:`~underactuated_os.simulation.simulate`.
        duration_s: the run's length [s], a whole number of periods.
        period_s: the control period [s] (default 2 ms, as in the paper).
        reference, policy, switch_to, stop_when: as for ``simulate``.
        torque_limit: symmetric limit on each active torque [N m] (default: the URDF's effort limits).
        saturate: clip a torque beyond the limit (as ``simulate`` does) instead of stopping.
        watchdog_s: the longest time without a new sample [s] (default: 10 periods, at least 20 ms).
        max_overruns: overruns in a row allowed before the loop stops (a period that ends after the next deadline
            is one; a period on time resets the count).
        max_total_overruns: overruns allowed in the whole run (None: no limit).
        priority: run the loop's thread under the real-time scheduler ``SCHED_FIFO`` at this priority (1-99; Linux,
            root or ``CAP_SYS_NICE``), restored at the end; None (default): the normal scheduler.
        law: ``"python"`` (the supervisor's own step) or ``"compiled"`` (:class:`~.compiled_law.CompiledTracking`).
        release_brakes: release the brakes at start when they hold.
        log_path: where the log is written at the end (``.npz`` and ``.csv``), atomically; None: not written.
        handle_signals: stop safely on SIGINT and SIGTERM (main thread only).
        clock: the loop's clock (default: the arm's ``clock`` attribute if it has one, else the monotonic clock).
    """

    def __init__(self, arm: ArmInterface, controller, *, duration_s: float, period_s: float = 0.002,
                 reference: Callable | None = None, policy: str = "raise", switch_to=None, stop_when=None,
                 torque_limit=None, saturate: bool = False, watchdog_s: float | None = None, max_overruns: int = 10,
                 max_total_overruns: int | None = None, priority: int | None = None, law: str = "python",
                 release_brakes: bool = True, log_path: str | os.PathLike | None = None,
                 handle_signals: bool = True, clock=None):
        self.arm = arm
        self.period_s = check_number("period_s", period_s, low=0.0, low_open=True, unit=" s",
                                     fix="Pass a positive period, e.g. 0.002.")
        self.watchdog_s = (max(10 * self.period_s, 0.02) if watchdog_s is None else
                           check_number("watchdog_s", watchdog_s, low=0.0, low_open=True, unit=" s"))
        self.max_overruns = check_int("max_overruns", max_overruns, low=0)
        self.max_total_overruns = (None if max_total_overruns is None else
                                   check_int("max_total_overruns", max_total_overruns, low=0))
        self.priority = None if priority is None else check_int("priority", priority, low=1, high=99)
        self.law = check_choice("law", law, ("python", "compiled"), "Pass law='python' or law='compiled'.")
        self.saturate = bool(saturate)
        self.release_brakes = bool(release_brakes)
        self.log_path = None if log_path is None else Path(log_path)
        self.handle_signals = handle_signals
        self.clock = clock if clock is not None else getattr(arm, "clock", None) or MonotonicClock()
        self._run_args = dict(controller=controller, duration=duration_s, reference=reference, policy=policy,
                              switch_to=switch_to, stop_when=stop_when, torque_limit=torque_limit)

    def _prepare(self, m0):
        a = self._run_args
        robot = self.arm.robot
        sup, _, _, limit, n_steps, _ = prepare_run(
            robot, a["controller"], m0.q, m0.v, a["duration"], self.period_s, None, reference=a["reference"],
            stop_when=a["stop_when"], policy=a["policy"], switch_to=a["switch_to"], torque_limit=a["torque_limit"])
        source = None if limit is None else "torque_limit"
        if limit is None:
            limit = effort_limits(robot)
            source = None if limit is None else "urdf effort"
        if self.law == "compiled":
            from .compiled_law import CompiledTracking

            sup = CompiledTracking(sup)
        return sup, limit, source, n_steps

    def run(self) -> LoopResult:
        """Run until the duration ends, the supervisor stops, or a fault; always end in the safe state.

        Raises:
            InvalidArgument: a setting out of its domain (checked before any torque is written).
        """
        arm, clock, dt = self.arm, self.clock, self.period_s
        with StopSignals(self.handle_signals) as signals:  # a signal from here on ends in the safe state
            arm.open()
            try:
                sup, limit, source, n_steps = self._prepare(arm.read())
            except BaseException:
                arm.close()
                raise
            robot = arm.robot
            log = SimulationLog.empty(robot, sup, n_steps + 1, {
                "control_dt_s": dt, "duration_s": float(self._run_args["duration"]), "engine": "realtime loop",
                "arm": arm.name, "law": self.law, "clock": type(clock).__name__, "watchdog_s": self.watchdog_s,
                "max_overruns": self.max_overruns, "max_total_overruns": self.max_total_overruns,
                "priority": self.priority, "torque_limit_source": source,
                "torque_limit_N_m": None if limit is None else [float(x) if np.isfinite(x) else None for x in limit],
                **dict(getattr(arm, "meta", {}) or {})})
            timing = TimingStats(n_steps + 1, dt)
            watchdog = SensorWatchdog(self.watchdog_s)
            monitor = LimitMonitor(robot)
            start_run(sup)  # as simulate: the controllers' on-line estimates start again
            rows, reason, fault = 0, COMPLETED, False
            with realtime_priority(self.priority) as granted:
                log.meta["priority_granted"] = granted
                try:
                    rows, reason, fault = self._periods(sup, log, timing, watchdog, monitor, signals, limit,
                                                        n_steps)
                except BaseException as e:  # KeyboardInterrupt outside the main thread, or an arm that failed
                    reason, fault = f"loop interrupted: {type(e).__name__}: {e}", True
                    log.events.append({"t": rows * dt, "kind": "error", "error": type(e).__name__,
                                       "message": str(e)})
                    self._end(log, rows, timing, watchdog, reason, self._safe_state(log, rows, reason))
                    raise
                finally:
                    if not log.events_of("safe_stop"):
                        safe = self._safe_state(log, rows, reason)
            path = self._end(log, rows, timing, watchdog, reason, safe)
        return LoopResult(log, reason, fault, safe, path)

    def _end(self, log, rows, timing, watchdog, reason, safe) -> Path | None:
        """After the safe state: the log's last meta, the arm closed, the log written (atomically)."""
        self._finish(log, rows, timing, watchdog, reason, safe)
        self._close(log)
        return None if self.log_path is None else log.save(self.log_path)[0]

    def _periods(self, sup, log, timing, watchdog, monitor, signals, limit, n_steps) -> tuple[int, str, bool]:
        """The periods of the run; returns (rows logged, reason, fault)."""
        arm, clock, dt = self.arm, self.clock, self.period_s
        if self.release_brakes and arm.has_brakes and arm.brakes_engaged():
            arm.command_brakes(False)
            log.events.append({"t": 0.0, "kind": "brake_command", "engage": False, "source": "loop start"})
        t0 = clock.now()
        k = row = in_a_row = 0
        while k <= n_steps:
            deadline = t0 + k * dt
            clock.sleep_until(deadline)
            start = clock.now()
            t = k * dt
            why = signals.reason()
            if why is not None:
                return row, why, True
            m = arm.read()
            read_at = clock.now()
            why = watchdog.check(m, read_at)
            faults = arm.faults()
            if why is None and faults:
                why = "arm fault: " + "; ".join(faults)
            if why is None:
                why, events = limit_reason(monitor, t, m.q, m.v)
                log.events += events
            if why is not None:
                return row, why, True
            try:
                out, tau = control_step(sup, log, row, t, m.q, m.v, m.q, m.v, bool(m.brakes_engaged), limit)
            except DynamicSingularityError as e:
                return row, f"dynamic singularity: {e}", True
            except KinematicSingularityError as e:
                return row, f"kinematic singularity: {e}", True
            except Exception as e:  # any controller bug: the arm must not keep its last torque
                return row, f"controller exception: {type(e).__name__}: {e}", True
            row += 1
            if not np.all(np.isfinite(tau)):
                return row, f"non-finite torque {tau.tolist()} at t = {t:.4f} s", True
            if log.saturated[row - 1] and not self.saturate:
                return row, (f"torque limit crossed at t = {t:.4f} s: commanded {np.asarray(out.tau).tolist()} "
                             f"N m, limit {limit.tolist()} N m"), True
            if k == n_steps:  # the last sample is evaluated for its row, like simulate's; its torque is not applied
                return row, COMPLETED, False
            if out.brake_command is not None and arm.has_brakes:
                arm.command_brakes(bool(out.brake_command))
                log.events.append({"t": t, "kind": "brake_command", "engage": bool(out.brake_command),
                                   "source": "controller"})
            arm.write_torque(tau)
            timing.record(start, deadline, read_at, clock.now())
            if out.stop:
                log.events.append({"t": t, "kind": "stop", "reason": out.stop})
                return row, COMPLETED, False
            k += 1
            now = clock.now()
            if now <= t0 + k * dt + 1e-12 * dt:
                in_a_row = 0
                continue
            # this period's work ran past the next deadline: the deadlines missed are skipped
            timing.overruns += 1
            in_a_row += 1
            late = min(int(np.floor((now - t0) / dt)) + 1, n_steps)  # the last period is always evaluated
            timing.skipped += late - k
            log.events.append({"t": t, "kind": "overrun", "skipped": late - k})
            k = late
            if in_a_row > self.max_overruns:
                return row, (f"too many overruns: {in_a_row} periods in a row ran past their deadline "
                             f"(max_overruns {self.max_overruns}, period {dt * 1e3:.3g} ms)"), True
            if self.max_total_overruns is not None and timing.overruns > self.max_total_overruns:
                return row, (f"too many overruns: {timing.overruns} periods ran past their deadline "
                             f"(max_total_overruns {self.max_total_overruns}, period {dt * 1e3:.3g} ms)"), True
        return row, COMPLETED, False

    def _safe_state(self, log: SimulationLog, rows: int, reason: str) -> bool:
        """Zero torque, brakes engaged, the reason logged; returns whether every command went through."""
        arm = self.arm
        t = self.clock.now()
        ok = True
        try:
            arm.write_torque(np.zeros(arm.robot.n_active))
        except Exception as e:  # noqa: BLE001 - the brakes must still be tried
            ok = False
            log.events.append({"t": t, "kind": "error", "error": type(e).__name__, "message": f"zero torque: {e}"})
        if arm.has_brakes:
            try:
                arm.command_brakes(True)
            except Exception as e:  # noqa: BLE001
                ok = False
                log.events.append({"t": t, "kind": "error", "error": type(e).__name__, "message": f"brakes: {e}"})
        log.events.append({"t": max(rows - 1, 0) * self.period_s, "kind": "safe_stop", "reason": reason,
                           "torque": "zero", "brakes": "engaged" if arm.has_brakes else "not modeled",
                           "commands_ok": ok})
        return ok

    def _close(self, log: SimulationLog) -> None:
        try:
            self.arm.close()
        except Exception as e:  # noqa: BLE001 - the safe state was commanded already
            log.events.append({"t": self.clock.now(), "kind": "error", "error": type(e).__name__,
                               "message": f"close: {e}"})

    def _finish(self, log, rows, timing, watchdog, reason, safe) -> None:
        log.truncated(rows)
        log.meta.update({"stop_reason": reason, "safe_state": bool(safe), "timing": timing.meta(),
                         "stale_reads": watchdog.stale_reads,
                         "saturated_samples": int(np.count_nonzero(log.saturated[:rows]))})
        extra = getattr(self.arm, "counters", None)
        if callable(extra):
            try:
                log.meta["arm_counters"] = dict(extra())
            except Exception as e:  # noqa: BLE001 - the counters are informative
                log.meta["arm_counters"] = {"error": str(e)}
