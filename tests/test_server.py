"""The local meshcat server (viz/server.py): localhost only, never outliving its process, and what a browser
connected to it shows."""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time
import urllib.request
from pathlib import Path

import pytest

umsgpack = pytest.importorskip("umsgpack")
pytest.importorskip("meshcat")

from support.chromium import needs_chromium, orange_pixels, screenshot  # noqa: E402 - after the skips

from underactuated_os.viz import play  # noqa: E402


def process_gone(pid: int) -> bool:
    """No running process with this id (a zombie, already dead and waiting to be reaped, counts as gone)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    with contextlib.suppress(OSError):
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    return False


def wait_gone(pid: int, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if process_gone(pid):
            return True
        time.sleep(0.05)
    return process_gone(pid)


def kill_if_alive(pid: int | None) -> None:
    if pid is not None and not process_gone(pid):
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


def read_line(stream, timeout_s: float) -> str | None:
    box: list[str] = []
    reader = threading.Thread(target=lambda: box.append(stream.readline()), daemon=True)
    reader.start()
    reader.join(timeout_s)
    return box[0] if box else None


def non_loopback_ipv4() -> list[str]:
    """This machine's IPv4 addresses other than 127.0.0.0/8 (no packet is sent to find them)."""
    found: set[str] = set()
    ip = shutil.which("ip")
    if ip:
        with contextlib.suppress(OSError, subprocess.SubprocessError):
            out = subprocess.run([ip, "-4", "-o", "addr", "show"], capture_output=True, text=True, timeout=10).stdout
            found.update(re.findall(r"\binet (\d+\.\d+\.\d+\.\d+)/", out))
    with contextlib.suppress(OSError):
        found.update(info[4][0] for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET))
    with contextlib.suppress(OSError), socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.connect(("192.0.2.1", 9))  # UDP connect only picks the route's source address
        found.add(s.getsockname()[0])
    return sorted(a for a in found if not a.startswith("127.") and a != "0.0.0.0")


def test_server_listens_on_localhost_only(server):
    assert server.web_url.startswith("http://127.0.0.1:") and server.zmq_url.startswith("tcp://127.0.0.1:")
    zmq_port = int(server.zmq_url.rsplit(":", 1)[1])
    for port in (server.port, zmq_port):
        socket.create_connection(("127.0.0.1", port), timeout=5).close()
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))  # never through a proxy
    with opener.open(server.web_url, timeout=10) as r:
        assert r.status == 200 and b"MeshCat" in r.read()
    addresses = non_loopback_ipv4()
    if not addresses:
        pytest.skip("this machine has no non-loopback IPv4 address to test the refusal on")
    for addr in addresses:
        for port in (server.port, zmq_port):
            with pytest.raises(ConnectionRefusedError):
                socket.create_connection((addr, port), timeout=5).close()


CHILD = textwrap.dedent("""
    import sys, time
    from underactuated_os.viz import start_viewer, viewer_server
    start_viewer()
    print(viewer_server().pid, flush=True)
    if sys.argv[1] != "exit":
        time.sleep(60)
""")


# Runs CHILD, SIGKILLs it (no atexit, no handler) and, as a child subreaper, reaps the orphaned server when it
# exits by itself (pipe watch / PR_SET_PDEATHSIG); prints the server's PID and whether it was reaped.
SIGKILL_HELPER = textwrap.dedent("""
    import ctypes, os, signal, subprocess, sys, time
    ctypes.CDLL(None).prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER
    child = subprocess.Popen([sys.executable, "-c", sys.argv[1], "sleep"], stdout=subprocess.PIPE, text=True)
    pid = int(child.stdout.readline())
    child.kill()
    child.wait()
    deadline = time.monotonic() + 10
    reaped = False
    while time.monotonic() < deadline and not reaped:
        try:
            reaped = os.waitpid(pid, os.WNOHANG)[0] == pid
        except ChildProcessError:  # not re-parented to us yet
            pass
        time.sleep(0.05)
    if not reaped:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    print(pid, reaped, flush=True)
""")


@pytest.mark.parametrize("how", ["exit", "sigterm", "sigkill"])
def test_server_does_not_outlive_its_process(how):
    if how == "sigkill" and not sys.platform.startswith("linux"):
        pytest.skip("the SIGKILL variant uses Linux's PR_SET_CHILD_SUBREAPER to reap the orphan")
    server_pid = None
    if how == "sigkill":
        out = subprocess.run([sys.executable, "-c", SIGKILL_HELPER, CHILD], capture_output=True, text=True,
                             timeout=60)
        pid_text, reaped = out.stdout.split()
        server_pid = int(pid_text)
        assert reaped == "True", "the server outlived its SIGKILLed parent"
        assert wait_gone(server_pid)
        return
    proc = subprocess.Popen([sys.executable, "-c", CHILD, how], stdout=subprocess.PIPE, text=True)
    try:
        line = read_line(proc.stdout, 60)
        assert line, "the child did not report the server's PID"
        server_pid = int(line)
        if how == "sigterm":
            assert not process_gone(server_pid)  # running while its parent sleeps
            proc.send_signal(signal.SIGTERM)
            assert proc.wait(timeout=20) == -signal.SIGTERM  # the handler chained to the default action
        else:
            assert proc.wait(timeout=20) == 0
        assert wait_gone(server_pid), f"the meshcat server (PID {server_pid}) outlived its parent ({how})"
        assert not Path(f"/proc/{server_pid}").exists() or not sys.platform.startswith("linux")  # reaped too
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        kill_if_alive(server_pid)


@needs_chromium
def test_chromium_shows_the_live_scene(tmp_path, server, fig6a):
    plant, log = fig6a
    vis = server.visualizer()
    vis.delete()  # the server is shared by the session: earlier tests' robots would shrink this one in the frame
    play(plant, log, viewer=vis, rate=100.0)
    # the page connects to the server's websocket (127.0.0.1) and receives the scene; virtual time would not wait,
    # so the screenshot is taken after a real-time wait, which a loaded CI machine may need longer for (a first
    # run in a fresh CI clone once showed an empty page after 3 s): try again with longer waits
    counts = []
    for i, wait_ms in enumerate((3000, 8000, 20000)):
        run_dir = tmp_path / f"try{i}"
        run_dir.mkdir()
        img = screenshot(server.web_url, run_dir, f"--timeout={wait_ms}")
        counts.append(int(orange_pixels(img).sum()))
        if counts[-1] > 300:
            break
    assert counts[-1] > 300, f"the live viewer does not show the arm (orange pixels per try: {counts})"
