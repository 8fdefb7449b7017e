"""The virtual arm's UDP messages: a fixed little-endian header, then float64 values.

Header (``<4sBBBBId``, 20 bytes): magic ``b"UOSA"``, protocol version (:data:`VERSION`), message type, flags,
count of float64 values that follow (0-255), sequence number (uint32), timestamp [s] (float64). Types:

========== ========= =================================================================================
type       direction values
========== ========= =================================================================================
HELLO      to arm    none; the arm answers INFO and streams STATE to the sender from then on
INFO       from arm  nq, nv, r, period [s], has brakes (0/1)
RESET      to arm    q (nq), v (nv): the plant restarts there (its clock at 0); flags bit 0: brakes engaged
STATE      from arm  q (nq), v (nv) as measured; flags: bit 0 brakes engaged, bit 1 torque timed out, bit 2 fault
TORQUE     to arm    tau (r) [N m], held until the next one (zero after the arm's torque timeout)
BRAKE      to arm    none; flags bit 0: engage (1) or release (0)
STATUS_REQ to arm    none; the arm answers STATUS
STATUS     from arm  the arm's counters, in the order of :data:`STATUS_FIELDS`; flags bit 0 brakes engaged
BYE        to arm    none; the arm stops streaming and ends
FAULTS     to arm    loss, reorder, delay [s], stop after [s], freeze after [s] (negative: never): the fault
                     injection of :class:`~.virtual_arm.VirtualArmServer`, set while it runs (rehearsals, tests)
========== ========= =================================================================================

:func:`decode` returns None for anything else (wrong magic, version or type, short, wrong length, a count that
does not match the body, non-finite values): the receiver drops it and counts it, never raises.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

__all__ = ["HEADER", "MAGIC", "STATUS_FIELDS", "VERSION", "Message", "decode", "encode"]

MAGIC = b"UOSA"
VERSION = 1
HEADER = struct.Struct("<4sBBBBId")
"""magic, version, type, flags, count, seq, timestamp [s]."""
MAX_VALUES = 255

HELLO, INFO, RESET, STATE, TORQUE, BRAKE, STATUS_REQ, STATUS, BYE, FAULTS = range(1, 11)
TYPES = {HELLO: "HELLO", INFO: "INFO", RESET: "RESET", STATE: "STATE", TORQUE: "TORQUE", BRAKE: "BRAKE",
         STATUS_REQ: "STATUS_REQ", STATUS: "STATUS", BYE: "BYE", FAULTS: "FAULTS"}

FLAG_BRAKES = 1
FLAG_TORQUE_TIMEOUT = 2
FLAG_FAULT = 4

STATUS_FIELDS = ("received", "dropped_malformed", "dropped_unknown", "dropped_stale", "sent", "lost_simulated",
                 "reordered_simulated", "torque_timeouts", "periods", "overruns")
"""The virtual arm's counters in a STATUS message."""


@dataclass(frozen=True)
class Message:
    """One decoded message."""

    kind: int
    seq: int
    stamp_s: float
    values: np.ndarray
    flags: int = 0


def encode(kind: int, seq: int, stamp_s: float, values=(), flags: int = 0) -> bytes:
    """The bytes of one message (``values``: at most :data:`MAX_VALUES` float64)."""
    vals = np.ascontiguousarray(values, dtype="<f8").reshape(-1)
    if vals.size > MAX_VALUES:
        raise ValueError(f"a message holds at most {MAX_VALUES} values, not {vals.size}")
    return HEADER.pack(MAGIC, VERSION, kind, flags & 0xFF, vals.size, seq & 0xFFFFFFFF, float(stamp_s)) + \
        vals.tobytes()


def decode(data: bytes, expect: dict[int, int] | None = None) -> Message | None:
    """The message in ``data``, or None when it is malformed or unknown.

    Args:
        expect: per message type, the number of values it must carry (a type missing here takes any count).
    """
    if len(data) < HEADER.size:
        return None
    magic, version, kind, flags, count, seq, stamp = HEADER.unpack_from(data)
    if magic != MAGIC or version != VERSION or kind not in TYPES or len(data) != HEADER.size + 8 * count:
        return None
    if expect is not None and kind in expect and expect[kind] != count:
        return None
    values = np.frombuffer(data, dtype="<f8", count=count, offset=HEADER.size).astype(float)
    if not np.isfinite(stamp) or not np.all(np.isfinite(values)):
        return None
    return Message(kind, int(seq), float(stamp), values, int(flags))
