"""The UDP client of the virtual arm: an :class:`~.interface.ArmInterface` over the messages of :mod:`.protocol`.

:meth:`VirtualArmClient.read` drains the socket and keeps the newest STATE: a packet older than the newest
(a reordered one) is dropped and counted, so is one it cannot decode; when nothing new came it returns the last
sample again (same timestamp: the loop's watchdog counts it stale).
"""

from __future__ import annotations

import select
import socket
import time

import numpy as np

from ..exceptions import VirtualArmError
from ..model import Robot
from . import protocol as P
from .interface import Measurement
from .virtual_arm import HOST

__all__ = ["VirtualArmClient"]


class VirtualArmClient:
    """The virtual arm at ``127.0.0.1:port``, as an arm interface.

    Args:
        robot: the arm's model (its joints must be the virtual arm's).
        port: the virtual arm's UDP port.
        q0, v0: when given, the virtual arm restarts there on :meth:`open` (its plant, not its clock).
        brakes_engaged: the brakes' state at that restart.
        timeout_s: how long :meth:`open` waits for the arm's INFO and first STATE [s].
    """

    def __init__(self, robot: Robot, port: int, *, q0=None, v0=None, brakes_engaged: bool = True,
                 timeout_s: float = 5.0):
        self.robot = robot
        self.port = int(port)
        self.name = f"virtual arm (udp {HOST}:{self.port})"
        self.has_brakes = robot.n_passive > 0
        self.q0 = None if q0 is None else np.array(robot.check_q(q0, "q0"), dtype=float)
        self.v0 = np.zeros(robot.nv) if v0 is None else np.array(robot.check_v(v0, "v0"), dtype=float)
        self.reset_engaged = bool(brakes_engaged)
        self.timeout_s = float(timeout_s)
        self.sock: socket.socket | None = None
        self._latest: Measurement | None = None
        self._flags = 0
        self._seq = 0
        self._status: np.ndarray | None = None
        self._expect = {P.STATE: robot.nq + robot.nv, P.INFO: 5, P.STATUS: len(P.STATUS_FIELDS)}
        self.stats = {"received": 0, "dropped_malformed": 0, "dropped_reordered": 0, "dropped_unknown": 0,
                      "sent": 0}

    # ------------------------------------------------------------------ sockets
    def _send(self, kind: int, values=(), flags: int = 0) -> None:
        self._seq += 1
        self.sock.sendto(P.encode(kind, self._seq, time.monotonic(), values, flags), (HOST, self.port))
        self.stats["sent"] += 1

    def _drain(self, wait_s: float = 0.0) -> list[P.Message]:
        """Handle what arrived (waiting up to ``wait_s`` for the first packet); returns the non-STATE messages."""
        others = []
        if wait_s > 0:
            select.select([self.sock], [], [], wait_s)
        while True:
            try:
                data = self.sock.recv(4096)
            except (BlockingIOError, InterruptedError):
                return others
            except OSError:  # ICMP port unreachable: the arm is gone; the watchdog will tell
                return others
            self.stats["received"] += 1
            m = P.decode(data, self._expect)
            if m is None:
                self.stats["dropped_malformed"] += 1
            elif m.kind == P.STATE:
                self._state(m)
            elif m.kind in (P.INFO, P.STATUS):
                others.append(m)
            else:
                self.stats["dropped_unknown"] += 1

    def _state(self, m: P.Message) -> None:
        if self._latest is not None and m.seq <= self._latest.seq:
            self.stats["dropped_reordered"] += 1
            return
        nq = self.robot.nq
        self._flags = m.flags
        self._latest = Measurement(m.values[:nq].copy(), m.values[nq:].copy(), m.stamp_s, m.seq,
                                   bool(m.flags & P.FLAG_BRAKES))

    def _wait_for(self, what: str, kind: int | None, resend, timeout_s: float | None = None) -> P.Message | None:
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if resend is not None:
                resend()
            for m in self._drain(0.05):
                if m.kind == kind:
                    return m
            if kind is None and self._latest is not None:
                return None
        raise VirtualArmError(f"no {what} from the virtual arm at {HOST}:{self.port} within {timeout_s} s: "
                              "is `uos virtual-arm` running on that port?")

    # ------------------------------------------------------------------ the interface
    def open(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((HOST, 0))
        self.sock.setblocking(False)
        info = self._wait_for("INFO answer to HELLO", P.INFO, lambda: self._send(P.HELLO))
        r = self.robot
        nq, nv, na = (int(x) for x in info.values[:3])
        if (nq, nv, na) != (r.nq, r.nv, r.n_active):
            raise VirtualArmError(f"the virtual arm at port {self.port} has nq={nq}, nv={nv}, {na} active joints; "
                                  f"the robot {r.name} has nq={r.nq}, nv={r.nv}, {r.n_active}: start it with the "
                                  "same robot and passive joints")
        self.has_brakes = bool(info.values[4]) and r.n_passive > 0
        if self.q0 is not None:
            self._send(P.RESET, np.concatenate([self.q0, self.v0]), P.FLAG_BRAKES if self.reset_engaged else 0)
            self._drain(0.02)
            self._latest = None  # samples from before the restart are not this run's
        self._wait_for("STATE", None, None)

    def read(self) -> Measurement:
        self._drain()
        return self._latest

    def write_torque(self, tau) -> None:
        self._send(P.TORQUE, np.asarray(tau, dtype=float).reshape(self.robot.n_active))

    def command_brakes(self, engage: bool) -> None:
        self._send(P.BRAKE, (), P.FLAG_BRAKES if engage else 0)

    def brakes_engaged(self) -> bool:
        return bool(self._flags & P.FLAG_BRAKES)

    def faults(self) -> list[str]:
        if self._flags & P.FLAG_FAULT:
            return ["the virtual arm's plant failed (its state diverged); it holds its last state"]
        return []

    def status(self, timeout_s: float = 0.5) -> dict:
        """The virtual arm's counters (:data:`~.protocol.STATUS_FIELDS`).

        Raises:
            VirtualArmError: no answer within ``timeout_s`` [s].
        """
        m = self._wait_for("STATUS", P.STATUS, lambda: self._send(P.STATUS_REQ), timeout_s)
        out = {k: int(x) for k, x in zip(P.STATUS_FIELDS, m.values, strict=True)}
        out["brakes_engaged"] = int(bool(m.flags & P.FLAG_BRAKES))
        return out

    def counters(self) -> dict:
        """The client's counters and the arm's (``arm_...``), for the log."""
        out = dict(self.stats)
        try:
            out.update({f"arm_{k}": v for k, v in self.status(2.0).items()})
        except VirtualArmError as e:
            out["arm_status_error"] = str(e)
        return out

    def inject_faults(self, loss: float = 0.0, reorder: float = 0.0, delay_s: float = 0.0,
                      stop_after_s: float | None = None, freeze_after_s: float | None = None) -> None:
        """Set the virtual arm's fault injection (:meth:`.virtual_arm.VirtualArmServer.set_faults`; times after
        the next RESET, which :meth:`open` sends); works before :meth:`open` too (a socket of its own).
        """
        values = [loss, reorder, delay_s, -1.0 if stop_after_s is None else stop_after_s,
                  -1.0 if freeze_after_s is None else freeze_after_s]
        own = self.sock is None
        if own:
            self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.sock.bind((HOST, 0))
            self.sock.setblocking(False)
        try:
            self._send(P.FAULTS, values)
            if own:  # a STATUS round trip: the FAULTS message was handled
                self.status(self.timeout_s)
        finally:
            if own:
                self.close()

    def shutdown(self) -> None:
        """Ask the virtual arm to end (BYE)."""
        if self.sock is not None:
            self._send(P.BYE)

    def close(self) -> None:
        if self.sock is not None:
            self.sock.close()
            self.sock = None
