"""The virtual arm: a plant run in real time and served over UDP on 127.0.0.1 (the messages of :mod:`.protocol`).

:class:`VirtualArmServer` advances its plant one period per period of the monotonic clock (absolute deadlines;
a late period is caught up, up to :data:`CATCH_UP_PERIODS`, then skipped and counted), under the last torque
received (zero after ``torque_timeout_s`` without one, as a drive's watchdog does), and sends the measured state
(a :class:`~underactuated_os.simulation.Sensor`'s quantization and noise) to the client that said HELLO. Between
deadlines it reads and answers what arrives; a packet it cannot decode is dropped and counted, never raised.

Fault injection for rehearsals and tests: ``loss`` (each STATE dropped with this probability), ``reorder`` (held
back and sent after the next one), ``delay_s`` (every STATE sent this late), ``stop_after_s`` (no STATE from
this long after the start or the last RESET: a dead link), ``freeze_after_s`` (from then, the STATE's timestamp
and values stop changing: a frozen encoder); given at start or changed while it runs (a FAULTS message).
It runs in its own process (``uos virtual-arm ROBOT``, :mod:`.process`).
"""

from __future__ import annotations

import contextlib
import heapq
import select
import socket
import time
from collections.abc import Callable

import numpy as np

from ..checks import check_number
from ..model import Robot
from ..simulation.plant import make_plant
from ..simulation.sensors import Sensor, SensorState
from . import protocol as P

__all__ = ["CATCH_UP_PERIODS", "HOST", "MIN_IDLE_FRACTION", "VirtualArmServer"]

MIN_IDLE_FRACTION = 0.1
"""The least time the server waits for packets in each of its periods, as a fraction of the period."""
HOST = "127.0.0.1"
"""The only address the virtual arm listens on."""
CATCH_UP_PERIODS = 250
"""Plant periods a late server advances at once to keep up with the wall clock (half a second at 2 ms); more are
skipped (counted: the plant then lags the wall clock)."""


class VirtualArmServer:
    """A plant served over UDP on 127.0.0.1.

    Args:
        robot: the simulated arm; q0: its initial configuration (default: neutral).
        period_s: the plant's period and the STATE rate [s].
        engine, substeps: the plant's engine (:func:`~underactuated_os.simulation.plant.make_plant`).
        sensor: encoder quantization and noise of the STATE messages.
        brakes_engaged: whether the passive brakes hold at start (as a powered-down arm's do).
        loss, reorder: probabilities in [0, 1); delay_s: the STATE's delay [s].
        stop_after_s, freeze_after_s: times [s] after the start or the last RESET from which the STATE stops, or
            freezes (None: never).
        torque_timeout_s: the torque falls to zero after this long without a TORQUE message [s].
        port: the UDP port (0: any free one, see :attr:`port`); seed: of the loss and noise generators.
    """

    def __init__(self, robot: Robot, q0=None, *, period_s: float = 0.002, engine: str = "pinocchio",
                 substeps: int | None = None, sensor: Sensor | None = None, brakes_engaged: bool = True,
                 loss: float = 0.0, reorder: float = 0.0, delay_s: float = 0.0, stop_after_s: float | None = None,
                 freeze_after_s: float | None = None, torque_timeout_s: float = 0.05, port: int = 0, seed: int = 0):
        self.robot = robot
        self.period_s = check_number("period_s", period_s, low=0.0, low_open=True, unit=" s")
        self.set_faults(loss, reorder, delay_s, stop_after_s, freeze_after_s)
        self.torque_timeout_s = check_number("torque_timeout_s", torque_timeout_s, low=0.0, low_open=True)
        self.plant = make_plant(engine, robot, self.period_s, substeps)
        self.has_brakes = bool(self.plant.has_brakes) and robot.n_passive > 0
        self.engaged = bool(brakes_engaged) and self.has_brakes
        self._sensor_model = sensor
        self._rng = np.random.default_rng(seed)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        with contextlib.suppress(OSError):  # room for a burst (a flood is drained, dropped and counted)
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.sock.bind((HOST, int(port)))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.counters = dict.fromkeys(P.STATUS_FIELDS, 0)
        self.client: tuple[str, int] | None = None
        self._expect = {P.TORQUE: robot.n_active, P.RESET: robot.nq + robot.nv, P.HELLO: 0, P.BRAKE: 0,
                        P.STATUS_REQ: 0, P.BYE: 0, P.FAULTS: 5}
        self._seq = 0
        self._torque_seq = -1
        self._tau = np.zeros(robot.n_active)
        self._tau_at: float | None = None
        self._timed_out = False
        self._fault = False
        self._held: bytes | None = None  # a STATE held back to be sent after the next (reordering)
        self._queue: list[tuple[float, int, bytes]] = []  # (send time, seq, bytes): the delayed STATEs
        self._frozen: tuple | None = None  # (stamp, values, flags) of the last STATE
        self._t0 = time.monotonic()
        self._reset_at = 0.0  # the stamp of the last RESET [s]
        self._done = False
        self._reset(np.asarray(robot.neutral() if q0 is None else robot.check_q(q0, "q0"), float),
                    np.zeros(robot.nv))

    def set_faults(self, loss: float = 0.0, reorder: float = 0.0, delay_s: float = 0.0,
                   stop_after_s: float | None = None, freeze_after_s: float | None = None) -> None:
        """The fault injection (see the class): loss and reorder probabilities, delay [s], stop and freeze times
        [s] after the start or the last RESET (None: never).
        """
        for name, p in (("loss", loss), ("reorder", reorder)):
            check_number(name, p, low=0.0, high=1.0, high_open=True, fix="Pass a probability in [0, 1).")
        self.loss, self.reorder = float(loss), float(reorder)
        self.delay_s = check_number("delay_s", delay_s, low=0.0, high=1.0, unit=" s")
        self.stop_after_s = None if stop_after_s is None else check_number("stop_after_s", stop_after_s, low=0.0)
        self.freeze_after_s = None if freeze_after_s is None else check_number("freeze_after_s", freeze_after_s,
                                                                               low=0.0)
        self._frozen = None

    def _reset(self, q, v) -> None:
        v = np.array(v, dtype=float)
        if self.engaged:
            v[self.robot.passive_idx] = 0.0
        self.plant.reset(q, v)
        self._sensor = SensorState(self._sensor_model, self.robot, self.period_s)
        self._tau[:] = 0.0
        self._tau_at = None

    # ------------------------------------------------------------------ receiving
    def _handle(self, data: bytes, addr, now: float) -> None:
        self.counters["received"] += 1
        m = P.decode(data, self._expect)
        if m is None:
            self.counters["dropped_malformed"] += 1
            return
        if m.kind == P.HELLO:
            self.client = addr
            r = self.robot
            info = [r.nq, r.nv, r.n_active, self.period_s, float(self.has_brakes)]
            self._send(P.encode(P.INFO, self._seq, self._stamp(now), info), addr)
        elif m.kind == P.RESET:
            self.client = addr
            self.engaged = bool(m.flags & P.FLAG_BRAKES) and self.has_brakes
            self._reset(m.values[: self.robot.nq], m.values[self.robot.nq:])
            self._torque_seq = -1
            self._reset_at = self._stamp(now)
            self._frozen = None
        elif m.kind == P.TORQUE:
            if m.seq <= self._torque_seq:
                self.counters["dropped_stale"] += 1
                return
            self._torque_seq = m.seq
            self._tau[:] = m.values
            self._tau_at = now
            self._timed_out = False
        elif m.kind == P.BRAKE:
            engage = bool(m.flags & P.FLAG_BRAKES) and self.has_brakes
            if engage and not self.engaged:
                self.plant.lock()
            self.engaged = engage
        elif m.kind == P.STATUS_REQ:
            self._send(P.encode(P.STATUS, self._seq, self._stamp(now), [self.counters[k] for k in P.STATUS_FIELDS],
                                P.FLAG_BRAKES if self.engaged else 0), addr)
        elif m.kind == P.BYE:
            self._done = True
        elif m.kind == P.FAULTS:
            loss, reorder, delay, stop, freeze = m.values
            try:
                self.set_faults(loss, reorder, delay, None if stop < 0 else stop, None if freeze < 0 else freeze)
            except ValueError:  # out of range: dropped like any malformed message
                self.counters["dropped_malformed"] += 1
        else:
            self.counters["dropped_unknown"] += 1

    def _receive(self, until: float) -> None:
        """Read and handle packets until the monotonic time ``until``; at least once, and waiting at least
        :data:`MIN_IDLE_FRACTION` of a period, even when late (a late server still answers, and leaves the CPU to
        others now and then even under ``SCHED_FIFO``).
        """
        wait = max(until - time.monotonic(), MIN_IDLE_FRACTION * self.period_s)
        while not self._done:
            ready, _, _ = select.select([self.sock], [], [], wait)
            if ready:
                for _ in range(256):  # a burst: bounded per wake-up
                    try:
                        data, addr = self.sock.recvfrom(4096)
                    except (BlockingIOError, InterruptedError):
                        break
                    except OSError:  # e.g. ICMP port unreachable from a gone client
                        break
                    self._handle(data, addr, time.monotonic())
                self._flush(time.monotonic())
            wait = until - time.monotonic()
            if wait <= 0:
                return

    # ------------------------------------------------------------------ sending
    def _stamp(self, now: float) -> float:
        return now - self._t0

    def _send(self, data: bytes, addr) -> None:
        try:
            self.sock.sendto(data, addr)
            self.counters["sent"] += 1
        except OSError:
            pass

    def _flush(self, now: float) -> None:
        while self._queue and self._queue[0][0] <= now and self.client is not None:
            _, _, data = heapq.heappop(self._queue)
            self._send(data, self.client)

    def _publish(self, now: float, stamp: float) -> None:
        since = stamp - self._reset_at
        if self.client is None or (self.stop_after_s is not None and since > self.stop_after_s):
            return
        if self.freeze_after_s is not None and since > self.freeze_after_s and self._frozen is not None:
            stamp, values, flags = self._frozen  # a frozen encoder: the same sample, under new sequence numbers
        else:
            q, v = self.plant.state()
            q_m, v_m = self._sensor.measure(q, v)
            flags = (P.FLAG_BRAKES if self.engaged else 0) | (P.FLAG_TORQUE_TIMEOUT if self._timed_out else 0) | \
                (P.FLAG_FAULT if self._fault else 0)
            values = np.concatenate([q_m, v_m])
            self._frozen = (stamp, values, flags)
        data = P.encode(P.STATE, self._seq, stamp, values, flags)
        self._seq += 1
        if self._rng.random() < self.loss:
            self.counters["lost_simulated"] += 1
            return
        if self._held is None and self._rng.random() < self.reorder:
            self._held = data
            self.counters["reordered_simulated"] += 1
            return
        for d in (data, self._held):
            if d is not None:
                heapq.heappush(self._queue, (now + self.delay_s, len(self._queue) + self._seq, d))
        self._held = None
        self._flush(now)

    # ------------------------------------------------------------------ the real-time loop
    def _advance(self, now: float) -> None:
        if self._tau_at is not None and now - self._tau_at > self.torque_timeout_s and not self._timed_out:
            self._tau[:] = 0.0
            self._timed_out = True
            self.counters["torque_timeouts"] += 1
        if self._fault:
            return
        try:
            self.plant.advance(self._tau, self.engaged)
        except Exception:  # noqa: BLE001 - a diverged plant is reported in the STATE flags, not raised
            self._fault = True
        self.counters["periods"] += 1

    def serve(self, max_duration_s: float | None = None, should_stop: Callable[[], bool] = lambda: False) -> dict:
        """Run until BYE, ``should_stop()``, or ``max_duration_s`` [s]; returns the counters."""
        dt = self.period_s
        self._t0 = time.monotonic()
        k = 0
        try:
            while not self._done and not should_stop():
                k += 1
                deadline = self._t0 + k * dt
                self._receive(deadline)
                now = time.monotonic()
                behind = int((now - self._t0) / dt) - k
                if behind > 0:
                    self.counters["overruns"] += 1
                    for _ in range(min(behind, CATCH_UP_PERIODS)):
                        self._advance(now)
                    k += behind
                self._advance(now)
                self._publish(now, k * dt)
                if max_duration_s is not None and now - self._t0 > max_duration_s:
                    break
        finally:
            self.sock.close()
        return dict(self.counters)
