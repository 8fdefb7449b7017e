"""The virtual arm over UDP: the protocol's encoding (random bytes never crash the decoder), the server's drops
and counts of malformed packets (a bounded garbage flood on loopback), the loop converging on the Fig. 6(a) step
against the arm in its own process, lost and reordered packets, the torque timeout; no process left.
"""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support.realtime import RecordingArm, children, fig6a, note_children, wait_gone

from underactuated_os.realtime import COMPLETED, ControlLoop
from underactuated_os.realtime import protocol as P
from underactuated_os.realtime.process import VirtualArmProcess
from underactuated_os.realtime.udp_client import VirtualArmClient
from underactuated_os.realtime.virtual_arm import VirtualArmServer


@pytest.fixture(autouse=True)
def _other_processes():
    """The processes other tests left running (a viewer server, a process pool) are not this test's orphans."""
    note_children()



# ---------------------------------------------------------------------------------------------- the protocol
def test_messages_round_trip():
    values = np.array([0.25, -1.5, 3e-12, 7.0])
    data = P.encode(P.STATE, 2**32 + 5, 12.5, values, P.FLAG_BRAKES)
    assert len(data) == P.HEADER.size + 8 * 4 == 52
    m = P.decode(data)
    assert (m.kind, m.seq, m.stamp_s, m.flags) == (P.STATE, 5, 12.5, P.FLAG_BRAKES)  # seq wraps at 2**32
    assert np.array_equal(m.values, values)
    assert P.decode(data, {P.STATE: 4}) is not None and P.decode(data, {P.STATE: 3}) is None


@pytest.mark.parametrize("bad", [
    b"", b"UOSA", P.encode(P.STATE, 1, 0.0, [1.0, 2.0])[:-1],  # short
    b"XXXX" + P.encode(P.STATE, 1, 0.0, [1.0])[4:],  # wrong magic
    P.encode(P.STATE, 1, 0.0, [1.0])[:4] + bytes([P.VERSION + 1]) + P.encode(P.STATE, 1, 0.0, [1.0])[5:],
    P.HEADER.pack(P.MAGIC, P.VERSION, 200, 0, 0, 1, 0.0),  # unknown type
    P.encode(P.TORQUE, 1, 0.0, [1.0]) + b"\0" * 8,  # count does not match the length
    P.encode(P.TORQUE, 1, float("nan"), [1.0]), P.encode(P.TORQUE, 1, 0.0, [float("inf")]),  # not finite
])
def test_malformed_messages_decode_to_none(bad):
    assert P.decode(bad) is None


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=120))
def test_random_bytes_never_raise(data):
    m = P.decode(data)
    assert m is None or (m.kind in P.TYPES and len(data) == P.HEADER.size + 8 * len(m.values))


@settings(max_examples=100, deadline=None)
@given(st.binary(min_size=0, max_size=64))
def test_random_bodies_behind_a_valid_header_never_raise(body):
    data = P.HEADER.pack(P.MAGIC, P.VERSION, P.TORQUE, 0, len(body) // 8, 3, 0.0) + body
    m = P.decode(data)
    assert m is None or len(body) % 8 == 0


# ---------------------------------------------------------------------------------------------- in a thread
@pytest.fixture
def served(arai):
    """A VirtualArmServer serving in a thread (for the packet-level tests), stopped after."""
    server = VirtualArmServer(arai, period_s=0.002)
    stop = threading.Event()
    thread = threading.Thread(target=server.serve, kwargs={"should_stop": stop.is_set, "max_duration_s": 30})
    thread.start()
    yield server
    stop.set()
    thread.join(5)
    assert not thread.is_alive()


def test_garbage_flood_is_dropped_and_counted(served, arai):
    rng = np.random.default_rng(3)
    good = P.encode(P.TORQUE, 1, 0.0, [0.0])  # arai2dof has one motor
    junk = [bytes(rng.integers(0, 256, n, dtype=np.uint8)) for n in rng.integers(0, 80, 1500)]
    junk += [good[:n] for n in range(len(good))]  # every truncation of a good packet
    junk += [P.encode(P.TORQUE, 1, 0.0, [0.0, 0.0]), P.encode(P.STATE, 1, 0.0, [0.0] * 4)]  # wrong count, type
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        t0 = time.monotonic()
        for i, data in enumerate(junk):
            s.sendto(data, ("127.0.0.1", served.port))
            if i % 50 == 49:
                time.sleep(0.005)  # bounded: about 1500 packets in a fraction of a second
        assert time.monotonic() - t0 < 5
    client = VirtualArmClient(arai, served.port)
    client.open()
    try:
        status = client.status(timeout_s=5.0)
    finally:
        client.close()
    dropped = status["dropped_malformed"] + status["dropped_unknown"]
    good = client.stats["sent"]  # HELLO and STATUS_REQ (resent while unanswered)
    # every packet of the flood that arrived was dropped and counted, and the arm still answers
    assert status["received"] - good <= dropped <= status["received"] - 2
    assert dropped >= 0.9 * len(junk)  # few lost in the kernel's buffer
    assert status["dropped_unknown"] >= 1  # the STATE sent to the arm


def test_torque_times_out_to_zero(served, arai):
    client = VirtualArmClient(arai, served.port, q0=arai.configuration([0.1, 0.2]), brakes_engaged=False)
    client.open()
    try:
        client.write_torque([1.0])
        time.sleep(0.2)  # no torque for longer than the 50 ms timeout
        status = client.status(timeout_s=5.0)
        m = client.read()
        assert status["torque_timeouts"] == 1
        assert m.seq > 0 and np.all(np.isfinite(m.q))
    finally:
        client.close()


def test_wrong_robot_is_refused(served, planar3):
    from underactuated_os.exceptions import VirtualArmError

    with pytest.raises(VirtualArmError, match="same robot"):
        VirtualArmClient(planar3, served.port).open()


# ---------------------------------------------------------------------------------------------- its own process
@pytest.fixture(scope="module")
def virtual_arm():
    """The virtual arm in a child process (``uos virtual-arm``), shared by this module's UDP runs."""
    with VirtualArmProcess("arai2dof") as child:
        yield child
    assert wait_gone(child.pid)


def _loop(port, duration_s, faults=None, **kwargs):
    s, _ = fig6a()
    client = VirtualArmClient(s.plant, port, q0=s.q0)
    client.inject_faults(**(faults or {}))
    arm = RecordingArm(client)
    kwargs.setdefault("watchdog_s", 0.5)
    result = ControlLoop(arm, s.controller, reference=s.reference, duration_s=duration_s, max_overruns=10**6,
                         **kwargs).run()
    return s, arm, result


def test_fig6a_step_converges_over_udp(virtual_arm):
    s, arm, result = _loop(virtual_arm.port, 1.6)
    assert result.reason == COMPLETED and result.safe and result.exit_code == 0
    log = result.log
    target = 0.05
    band = 0.02 * target  # the paper's settling band of the step
    assert abs(log.error[-1, 0]) < band
    assert abs(log.component("y")[-1] - target) < band
    assert "virtual arm (udp 127.0.0.1" in log.meta["arm"] and log.meta["timing"]["periods"] > 0
    assert arm.brakes == [False, True]  # released at start (the virtual arm starts braked), engaged at the end
    assert log.meta["arm_counters"]["arm_brakes_engaged"] == 1
    assert children(ignore={virtual_arm.pid}) == []


def test_lost_and_reordered_packets(virtual_arm):
    _, arm, result = _loop(virtual_arm.port, 0.6, {"loss": 0.2, "reorder": 0.2})
    assert result.reason == COMPLETED and result.safe
    c = result.log.meta["arm_counters"]
    assert c["arm_lost_simulated"] > 10 and c["arm_reordered_simulated"] > 10
    assert c["dropped_reordered"] > 0  # the late ones were older than the newest: dropped by the client
    assert arm.reads > 100
    assert np.all(np.isfinite(result.log.q))


def test_total_loss_ends_in_the_safe_state(virtual_arm):
    _, arm, result = _loop(virtual_arm.port, 2.0, {"stop_after_s": 0.1}, watchdog_s=0.05)
    assert result.fault and "stale sensor data" in result.reason and result.safe
    assert arm.torques[-1].tolist() == [0.0] and arm.brakes[-1] is True
    assert result.log.meta["arm_counters"]["arm_brakes_engaged"] == 1


def test_garbage_flood_during_a_run(virtual_arm):
    rng = np.random.default_rng(7)
    junk = [bytes(rng.integers(0, 256, n, dtype=np.uint8)) for n in rng.integers(0, 60, 1000)]

    def flood():
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for i, data in enumerate(junk):
                s.sendto(data, ("127.0.0.1", virtual_arm.port))
                if i % 50 == 49:
                    time.sleep(0.01)

    thread = threading.Thread(target=flood)
    thread.start()
    try:
        _, _, result = _loop(virtual_arm.port, 0.6)
    finally:
        thread.join(10)
    assert result.reason == COMPLETED and result.safe
    assert virtual_arm.proc.poll() is None  # still serving
    c = result.log.meta["arm_counters"]
    assert c["arm_dropped_malformed"] + c["arm_dropped_unknown"] > 0
