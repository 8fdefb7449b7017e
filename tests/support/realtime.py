"""Helpers of the real-time tests: an arm wrapper that records the commands and injects sensor faults, a
supervisor wrapper that raises or stalls, the Fig. 6(a) setup, and the check that no child process is left.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import psutil

from underactuated_os.realtime import Measurement, SimulatedArm
from underactuated_os.studies.paper.experiments import setup_experiment


def fig6a(**arm_kwargs):
    """(setup, a SimulatedArm on its plant at its start) of the paper's Fig. 6(a) step."""
    s = setup_experiment("fig6a")
    return s, SimulatedArm(s.plant, s.q0, period_s=s.controller.dt, **arm_kwargs)


class RecordingArm:
    """Wraps an arm: records every torque written and brake command, and injects faults into its samples.

    Args:
        freeze_after: from this read on, the same sample again (a sensor that stops updating).
        rewind_at: at this read, a sample whose timestamp went back (non-monotonic).
        speed_at: (read, rad/s): at this read, the first joint's measured speed is this.
    """

    def __init__(self, inner, *, freeze_after=None, rewind_at=None, speed_at=None):
        self.inner = inner
        self.robot, self.has_brakes, self.name = inner.robot, inner.has_brakes, "recording " + inner.name
        self.clock = getattr(inner, "clock", None)
        self.freeze_after, self.rewind_at, self.speed_at = freeze_after, rewind_at, speed_at
        self.torques: list[np.ndarray] = []
        self.brakes: list[bool] = []
        self.reads = 0
        self._frozen = None
        self.closed = False
        if hasattr(inner, "counters"):
            self.counters = inner.counters

    def open(self):
        self.inner.open()

    def read(self) -> Measurement:
        m = self.inner.read()
        self.reads += 1
        if self.freeze_after is not None and self.reads >= self.freeze_after:
            self._frozen = self._frozen or m
            return self._frozen
        if self.rewind_at is not None and self.reads == self.rewind_at:
            return replace(m, stamp_s=m.stamp_s - 0.01)
        if self.speed_at is not None and self.reads == self.speed_at[0]:
            v = m.v.copy()
            v[0] = self.speed_at[1]
            return replace(m, v=v)
        return m

    def write_torque(self, tau):
        self.torques.append(np.array(tau, dtype=float))
        self.inner.write_torque(tau)

    def command_brakes(self, engage):
        self.brakes.append(bool(engage))
        self.inner.command_brakes(engage)

    def brakes_engaged(self):
        return self.inner.brakes_engaged()

    def faults(self):
        return self.inner.faults()

    def close(self):
        self.closed = True
        self.inner.close()


class FaultySupervisor:
    """Wraps a supervisor: raises ``error`` from ``raise_at_s`` on, or sleeps ``stall_s`` in every step."""

    def __init__(self, sup, *, raise_at_s=None, error=None, stall_s=0.0):
        self.sup, self.raise_at_s, self.stall_s = sup, raise_at_s, stall_s
        self.error = RuntimeError("injected controller bug") if error is None else error
        self.robot, self.coords, self.active = sup.robot, sup.coords, sup.active

    def reset(self):
        self.sup.reset()

    def set_control_dt(self, dt):
        self.sup.set_control_dt(dt)

    def controllers(self):
        return self.sup.controllers()

    def step(self, t, q, v, engaged):
        if self.raise_at_s is not None and t >= self.raise_at_s - 1e-12:
            raise self.error
        if self.stall_s:
            time.sleep(self.stall_s)
        return self.sup.step(t, q, v, engaged)


def assert_safe(result, arm: RecordingArm, reason: str):
    """The run ended in the safe state for ``reason``: the last torque zero, the brakes engaged, the reason in the
    log's events and meta, a fault's exit code, the arm closed.
    """
    assert result.fault and result.exit_code == 1, result.reason
    assert reason in result.reason
    assert result.safe
    assert np.array_equal(arm.torques[-1], np.zeros(arm.robot.n_active))
    assert arm.brakes[-1] is True
    counters = result.log.meta.get("arm_counters")
    if counters is not None:  # the virtual arm said, after the safe state's commands, that its brakes hold
        assert counters["arm_brakes_engaged"] == 1, counters
    else:
        assert arm.brakes_engaged()
    stops = result.log.events_of("safe_stop")
    assert len(stops) == 1 and reason in stops[0]["reason"] and stops[0]["torque"] == "zero"
    assert reason in result.log.meta["stop_reason"]
    assert arm.closed


def arm_status(port: int, timeout_s: float = 2.0) -> dict:
    """A virtual arm's counters, asked from a socket of our own (it does not take the arm's stream)."""
    import socket

    from underactuated_os.realtime import protocol as P

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.settimeout(0.1)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            s.sendto(P.encode(P.STATUS_REQ, 1, 0.0), ("127.0.0.1", port))
            try:
                m = P.decode(s.recv(4096), {P.STATUS: len(P.STATUS_FIELDS)})
            except TimeoutError:
                continue
            if m is not None and m.kind == P.STATUS:
                return dict(zip(P.STATUS_FIELDS, map(int, m.values), strict=True))
    raise AssertionError(f"no STATUS from the virtual arm at port {port}")


_BEFORE: set[int] = set()


def note_children() -> None:
    """Remember this process's descendants now (other tests' long-lived ones: a viewer server, a process pool), so
    that :func:`children` reports only those started since."""
    _BEFORE.update(c.pid for c in psutil.Process().children(recursive=True))


def children(ignore=()) -> list[psutil.Process]:
    """This process's living descendants but those of pids ``ignore`` (a module's shared virtual arm) and those
    alive at the last :func:`note_children`."""
    out = []
    for c in psutil.Process().children(recursive=True):
        if c.pid in ignore or c.pid in _BEFORE:
            continue
        try:
            if c.status() != psutil.STATUS_ZOMBIE:
                out.append(c)
        except psutil.NoSuchProcess:
            pass
    return out


def wait_gone(pid: int, timeout_s: float = 5.0) -> bool:
    """Whether the process ``pid`` is gone (or a zombie) within ``timeout_s``."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.05)
    return False
