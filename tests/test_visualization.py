"""Meshcat views: HTML export, live playback, the local-only server and its shutdown, a headless Chromium render."""

from __future__ import annotations

import argparse
import base64
import contextlib
import json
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

import numpy as np
import pinocchio as pin
import pytest
from conftest import get_robot

import underactuated_os as uos
from underactuated_os.cli.view import add_view_command
from underactuated_os.studies.paper.experiments import run_experiment
from underactuated_os.viz import (
    Actor,
    MeshcatServer,
    VisualizationError,
    default_camera,
    play,
    record_html,
    scene_commands,
)
from underactuated_os.viz.scene import DEFAULT_FPS

umsgpack = pytest.importorskip("umsgpack")
pytest.importorskip("meshcat")

ORANGE = 0xFF8C00  # visualization.PASSIVE_RGBA as an int
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


# ---------------------------------------------------------------------------------------------------- helpers
@pytest.fixture(scope="module")
def fig6a():
    _, log, plant = run_experiment("fig6a")
    return plant, log


@pytest.fixture(scope="module")
def fig8():
    _, log, plant = run_experiment("fig8")
    return plant, log


@pytest.fixture(scope="module")
def server():
    with MeshcatServer() as s:
        yield s
    assert not s.alive


def synthetic_log(robot: uos.Robot, duration: float = 1.0, dt: float = 0.01) -> uos.SimulationLog:
    """A log that swings every joint by 0.3 rad, brakes on for the first fifth."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    angles = 0.4 + 0.3 * np.sin(np.pi * t / duration)[:, None] * np.ones(robot.nv)
    q = np.array([robot.configuration(a) for a in angles])
    n, r = len(t), robot.n_active
    return uos.SimulationLog(
        t=t, q=q, v=np.zeros((n, robot.nv)), tau=np.zeros((n, r)), p=np.zeros((n, 0)), x_des=np.zeros((n, 0)),
        xd_des=np.zeros((n, 0)), error=np.zeros((n, 0)), measure=np.full(n, np.nan), brake=t < duration / 5,
        mode=np.array(["operational"] * n), joint_names=list(robot.joint_names),
        active_joints=list(robot.active_joints), meta={"plant": robot.name},
    )


def decode_html(text: str) -> list[dict]:
    """The meshcat commands embedded in a page written by record_html."""
    m = re.search(r"var uosCommands = (\[.*?\]);", text, re.S)
    assert m, "no command array in the page"
    return [umsgpack.unpackb(base64.b64decode(c)) for c in json.loads(m.group(1))]


def unpack(commands: list[bytes]) -> list[dict]:
    return [umsgpack.unpackb(c) for c in commands]


def decode_server_scene(text: str) -> list[dict]:
    """The meshcat commands in the static HTML of a live server's scene."""
    return [umsgpack.unpackb(base64.b64decode(c)) for c in re.findall(r"octet-binary;base64,([A-Za-z0-9+/=]+)", text)]


def by_path(commands: list[dict], kind: str) -> dict[str, dict]:
    """The last command of a kind for each path."""
    return {c["path"]: c for c in commands if c["type"] == kind}


def object_colour(cmd: dict) -> int | None:
    mats = cmd["object"].get("materials") or []
    return mats[0]["color"] if mats else None


def matrix(cmd: dict) -> np.ndarray:
    return np.array(cmd["matrix"], dtype=float).reshape(4, 4).T  # meshcat sends column-major


def clips(commands: list[dict]) -> dict[str, dict]:
    anim = [c for c in commands if c["type"] == "set_animation"]
    assert len(anim) == 1
    return {a["path"]: {t["name"].lstrip("."): t for t in a["clip"]["tracks"]} for a in anim[0]["animations"]}


def frame_samples(log: uos.SimulationLog, fps: float) -> np.ndarray:
    t = log.t - log.t[0]
    times = np.arange(int(np.floor(t[-1] * fps + 1e-9)) + 1) / fps
    if t[-1] - times[-1] > 1e-9:
        times = np.append(times, t[-1])
    return np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, len(t) - 1)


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


# ---------------------------------------------------------------------------------------------------- HTML export
def test_record_html_is_self_contained_and_animated(tmp_path, fig6a):
    plant, log = fig6a
    out = record_html(plant, log, tmp_path / "fig6a.html", fps=20)
    assert out == tmp_path / "fig6a.html"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig6a.html"]  # atomic: no temporary left
    text = out.read_text(encoding="utf-8")
    # no remote resource: no src/href attribute at all, meshcat's script inline, the only URL an XML namespace
    assert not re.search(r"<script[^>]*\bsrc\s*=", text, re.I)
    assert not re.search(r"""\b(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", text, re.I)
    assert not re.search(r"""url\(\s*["']?(?:https?:)?//""", text, re.I)
    hosts = {m.group(1).lower() for m in re.finditer(r"https?://([^/\s\"'<>)]+)", text)}
    assert hosts <= {"www.w3.org"}, hosts
    assert "MeshCat.Viewer" in text and len(text) > 500_000
    commands = decode_html(text)
    objects = by_path(commands, "set_object")
    root = "/meshcat/uos/arai2dof"
    assert object_colour(objects[f"{root}/visuals/link2_0"]) == ORANGE  # joint2 is passive
    assert object_colour(objects[f"{root}/visuals/tip_0"]) == ORANGE
    assert object_colour(objects[f"{root}/visuals/link1_0"]) != ORANGE
    assert objects[f"{root}/trace"]["object"]["object"]["type"] == "Line"
    for node in ("brakes/joint2/engaged", "brakes/joint2/released", "ghost"):
        assert f"{root}/{node}" in objects
    # the animation: one key per display frame, the passive link moving, at 20 fps of simulated time
    tracks = clips(commands)
    link2 = tracks[f"{root}/visuals/link2_1"]  # the hub sphere, at joint2's origin
    n_frames = len(frame_samples(log, 20))
    assert n_frames == 61
    assert len(link2["position"]["keys"]) == len(link2["quaternion"]["keys"]) == n_frames
    positions = np.array([k["value"] for k in link2["position"]["keys"]])
    assert np.ptp(positions[:, 1]) > 0.01
    assert f"{root}/visuals/base_link_0" not in tracks  # the fixed base does not move
    # the final key is the final pose
    data = plant.model.createData()
    pin.forwardKinematics(plant.model, data, log.q[-1])
    np.testing.assert_allclose(positions[-1], data.oMi[plant.model.getJointId("joint2")].translation, atol=1e-6)


def test_record_overwrites_atomically(tmp_path, fig6a):
    plant, log = fig6a
    target = tmp_path / "run.html"
    target.write_text("old")
    record_html(plant, log, target, fps=5, title="second <run>")
    text = target.read_text()
    assert "<title>second &lt;run&gt;</title>" in text
    assert [p.name for p in tmp_path.iterdir()] == ["run.html"]


def test_brake_and_ghost_follow_the_log(fig8):
    plant, log = fig8  # brakes engaged during the 0.3 s launch, y (active) then tracks a ramp
    fps = 30.0
    commands = unpack(scene_commands(plant, log, fps=fps, rate=2.0))
    tracks = clips(commands)
    root = "/meshcat/uos/arai2dof"
    engaged = tracks[f"{root}/brakes/joint2/engaged"]["visible"]["keys"]
    released = tracks[f"{root}/brakes/joint2/released"]["visible"]["keys"]
    assert engaged[0]["value"] is True and engaged[-1]["value"] is False
    assert released[0]["value"] is False and released[-1]["value"] is True
    switch = [k["time"] / fps for k in engaged[1:] if k["value"] is False][0]
    t_release = log.t[np.argmax(~log.brake)]
    assert abs(switch - t_release) <= 1 / fps + 1e-9
    anim = [c for c in commands if c["type"] == "set_animation"][0]
    assert all(a["clip"]["fps"] == fps * 2.0 for a in anim["animations"])  # rate 2: twice real time
    # the ghost: y from x_des (the active component), x measured
    idx = frame_samples(log, fps)
    ghost = np.array([k["value"] for k in tracks[f"{root}/ghost"]["position"]["keys"]])
    assert len(ghost) == len(idx)
    np.testing.assert_allclose(ghost[:, 1], log.x_des[idx, 0], atol=1e-9)
    np.testing.assert_allclose(ghost[:, 0], log.component("x")[idx], atol=1e-9)
    # the desired path drawn when given
    path = np.column_stack([np.full(20, 0.4), np.linspace(-0.06, 0.26, 20), np.zeros(20)])
    objects = by_path(unpack(scene_commands(plant, log, fps=5, path_points=path)), "set_object")
    assert objects[f"{root}/path"]["object"]["object"]["type"] == "Line"


def test_several_robots_with_prefixes_and_offsets():
    arai, planar3 = get_robot("arai2dof"), get_robot("planar3")
    log_a, log_p = synthetic_log(arai, 0.5), synthetic_log(planar3, 0.5)
    commands = unpack(scene_commands([(arai, log_a), (planar3, log_p)], fps=10))
    transforms = by_path(commands, "set_transform")
    y_a = matrix(transforms["/meshcat/uos/arai2dof"])[1, 3]
    y_p = matrix(transforms["/meshcat/uos/planar3"])[1, 3]
    assert y_p - y_a > 2 * max(arai.reach(), planar3.reach())  # side by side, not overlapping
    objects = by_path(commands, "set_object")
    assert "/meshcat/uos/planar3/visuals/link3_0" in objects and "/meshcat/uos/arai2dof/visuals/link2_0" in objects
    # explicit prefixes and offsets, the same arm twice; the scene is centred on the origin for the camera
    commands = unpack(scene_commands([Actor(arai, log_a, prefix="left", offset=(0.0, -1.0, 0.0)),
                                      Actor(arai, log_a, prefix="right", offset=(0.0, 1.0, 0.0))], fps=10))
    transforms = by_path(commands, "set_transform")
    assert matrix(transforms["/meshcat/uos/left"])[1, 3] == pytest.approx(-1.0)
    assert matrix(transforms["/meshcat/uos/right"])[1, 3] == pytest.approx(1.0)
    assert np.allclose(matrix(transforms["/meshcat/uos"]), np.eye(4))


def test_reduced_model_geometry_matches_the_full_urdf():
    panda = get_robot("panda")  # fingers locked: robot.model is a reduced model
    assert panda.locked and panda.nq == 7
    log = synthetic_log(panda, 0.2, 0.1)
    commands = unpack(scene_commands(panda, log, fps=1))
    first = {}
    for c in commands:  # the first placement of every visual
        if c["type"] == "set_transform" and "/visuals/" in c["path"]:
            first.setdefault(c["path"].rsplit("/", 1)[1], matrix(c))
    full = pin.buildModelFromUrdf(str(panda.urdf_path))
    geom = pin.buildGeomFromUrdf(full, str(panda.urdf_path), pin.GeometryType.VISUAL, package_dirs=panda.package_dirs)
    q = pin.neutral(full)
    for name in full.names[1:]:
        jid = full.getJointId(name)
        value = panda.locked[name] if name in panda.locked else log.q[0][panda.model.joints[
            panda.model.getJointId(name)].idx_q]
        q[full.joints[jid].idx_q] = value
    data, gdata = full.createData(), pin.GeometryData(geom)
    pin.forwardKinematics(full, data, q)
    pin.updateGeometryPlacements(full, data, geom, gdata)
    assert len(first) == geom.ngeoms == 11  # the fingers' geometry is kept
    for i, go in enumerate(geom.geometryObjects):
        np.testing.assert_allclose(first[go.name], gdata.oMg[i].homogeneous, atol=1e-9, err_msg=go.name)
    objects = by_path(commands, "set_object")
    link4 = objects["/meshcat/uos/panda/visuals/panda_link4_0"]["object"]
    assert link4["geometries"][0]["type"] in ("_meshfile", "_meshfile_geometry") and object_colour(
        objects["/meshcat/uos/panda/visuals/panda_link4_0"]) == ORANGE
    assert objects["/meshcat/uos/panda/visuals/panda_link3_0"]["object"]["object"]["type"] == "_meshfile_object"


def test_bad_inputs_raise_typed_errors(tmp_path, fig6a):
    plant, log = fig6a
    with pytest.raises(VisualizationError, match="nq"):
        record_html(get_robot("planar3"), log, tmp_path / "x.html")
    with pytest.raises(VisualizationError, match="path_points"):
        scene_commands(plant, log, path_points=np.zeros((5, 4)))
    with pytest.raises(VisualizationError, match="rate"):
        scene_commands(plant, log, rate=0.0)
    with pytest.raises(uos.UnderactuatedError):
        scene_commands(plant, log, offset=(0.0, 1.0))
    assert not (tmp_path / "x.html").exists()


def test_default_camera_frames_a_planar_arm(arai):
    centre, eye = default_camera(arai)
    assert np.allclose(centre, 0)
    d = np.linalg.norm(eye)
    elevation = np.degrees(np.arcsin(eye[2] / d))
    assert 35 < elevation < 65  # above, at an angle
    # the 0.6 m workspace sphere fits in the 75 degree vertical field of view
    assert arai.reach() / d < np.sin(np.radians(75 / 2))


# ---------------------------------------------------------------------------------------------------- lazy import, CLI
def test_meshcat_is_imported_lazily_and_its_absence_explained(monkeypatch, fig6a, tmp_path):
    code = ("import sys, underactuated_os.viz, underactuated_os.viz.playback, underactuated_os.viz.html, "
            "underactuated_os.viz.server, underactuated_os.cli.view; print('meshcat' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "False"
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(ImportError, match="pip install meshcat"):
        record_html(*fig6a, tmp_path / "x.html")


def test_view_command_writes_html(tmp_path, fig6a, capsys):
    plant, log = fig6a
    npz = log.save_npz(tmp_path / "fig6a.npz")
    parser = argparse.ArgumentParser(prog="uos")
    add_view_command(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["view", str(npz), "--html", str(tmp_path / "out.html"), "--rate", "2", "--fps", "10"])
    assert args.func(args) == 0
    assert "out.html" in capsys.readouterr().out
    commands = decode_html((tmp_path / "out.html").read_text())
    assert object_colour(by_path(commands, "set_object")["/meshcat/uos/arai2dof/visuals/link2_0"]) == ORANGE
    args = parser.parse_args(["view", str(tmp_path / "missing.npz"), "--html", str(tmp_path / "y.html")])
    with pytest.raises(VisualizationError, match="cannot read the log"):
        args.func(args)
    args = parser.parse_args(["view", str(npz), "--robot", "planar3", "--passive", "joint2",
                              "--html", str(tmp_path / "z.html")])
    with pytest.raises(VisualizationError, match="nq"):
        args.func(args)


# ---------------------------------------------------------------------------------------------------- live server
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


def test_play_streams_at_the_requested_rate(server, fig6a):
    plant, log = fig6a
    vis = server.visualizer()
    t0 = time.perf_counter()
    play(plant, log, rate=10.0, viewer=vis, fps=20)
    elapsed = time.perf_counter() - t0
    assert elapsed >= (log.t[-1] - log.t[0]) / 10.0 - 1 / 200
    commands = decode_server_scene(vis.static_html())
    root = "/meshcat/uos/arai2dof"
    objects = by_path(commands, "set_object")
    assert object_colour(objects[f"{root}/visuals/link2_0"]) == ORANGE
    assert {f"{root}/brakes/joint2/engaged", f"{root}/ghost", f"{root}/trace"} <= set(objects)
    data = plant.model.createData()
    pin.forwardKinematics(plant.model, data, log.q[-1])
    final = matrix(by_path(commands, "set_transform")[f"{root}/visuals/link2_1"])  # the hub, at joint2
    np.testing.assert_allclose(final[:3, 3], data.oMi[plant.model.getJointId("joint2")].translation, atol=1e-6)
    # real time: a 1.2 s run never plays faster than 1.2 s / rate (frames behind the clock are skipped, so a loaded
    # machine makes it late, never early; only these lower bounds are asserted, as wall-clock upper bounds are flaky)
    short = synthetic_log(plant, 1.2)
    for rate in (1.0, 4.0):
        t0 = time.perf_counter()
        play(plant, short, rate=rate, viewer=vis)
        assert time.perf_counter() - t0 >= 1.2 / rate - 1 / DEFAULT_FPS


def test_play_waits_for_a_browser_that_may_leave(server):
    """A browser connects after the scene is drawn, then leaves mid-playback: the playback goes on to the end."""
    import asyncio

    import tornado.websocket

    arai = get_robot("arai2dof")
    received: list[int] = []

    def browser(hold_s: float):
        async def session():
            ws = await tornado.websocket.websocket_connect(server.web_url.replace("http:", "ws:")[: -len("static/")])
            n, end = 0, time.monotonic() + hold_s
            while time.monotonic() < end:
                with contextlib.suppress(asyncio.TimeoutError):
                    if await asyncio.wait_for(ws.read_message(), 0.1) is not None:
                        n += 1
            ws.close()
            received.append(n)

        asyncio.run(session())

    client = threading.Timer(0.3, browser, args=(0.5,))
    client.start()
    t0 = time.perf_counter()
    play(arai, synthetic_log(arai, 2.0), viewer=server.visualizer(), rate=2.0, wait_for_browser=True)
    elapsed = time.perf_counter() - t0
    client.join(10)
    assert received and received[0] > 10  # the scene, then frames
    assert 1.2 < elapsed < 5.0  # waited for the browser (0.3 s), then played 2 s at twice real time


def test_play_several_robots_in_one_scene(server):
    arai, planar3 = get_robot("arai2dof"), get_robot("planar3")
    vis = server.visualizer()
    play([(arai, synthetic_log(arai, 0.3)), (planar3, synthetic_log(planar3, 0.4))], viewer=vis, rate=5.0)
    objects = by_path(decode_server_scene(vis.static_html()), "set_object")
    assert "/meshcat/uos/arai2dof/visuals/link2_0" in objects and "/meshcat/uos/planar3/visuals/link3_0" in objects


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


# ---------------------------------------------------------------------------------------------------- Chromium render
def project(points: np.ndarray, eye: np.ndarray, width: int, height: int, fov_deg: float = 75.0) -> np.ndarray:
    """Pixel coordinates (column, row) of world points seen by meshcat's camera at ``eye`` looking at the origin."""
    forward = -eye / np.linalg.norm(eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    v = np.atleast_2d(points) - eye
    depth = v @ forward
    f = 1 / np.tan(np.radians(fov_deg) / 2)
    x_ndc = (v @ right) * f / (depth * width / height)
    y_ndc = (v @ up) * f / depth
    return np.column_stack([(x_ndc + 1) / 2 * width, (1 - y_ndc) / 2 * height])


def window(img: np.ndarray, px: np.ndarray, half: int = 3) -> np.ndarray:
    c, r = int(round(px[0])), int(round(px[1]))
    return img[max(r - half, 0): r + half + 1, max(c - half, 0): c + half + 1]


# Runs a command (chromium) in its own session as a child subreaper: when it is done, kills what is left of its
# session and reaps every descendant, so that no browser helper process outlives the test (not even as a zombie).
REAPER = textwrap.dedent("""
    import ctypes, os, signal, subprocess, sys, time

    def children():
        out = []
        for entry in filter(str.isdigit, os.listdir("/proc")):
            try:
                with open(f"/proc/{entry}/stat") as f:
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == os.getpid():
                        out.append(int(entry))
            except (OSError, ValueError):
                pass
        return out

    if sys.platform.startswith("linux"):
        ctypes.CDLL(None).prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER: orphaned helpers come back to us
    with open(sys.argv[1], "wb") as log:
        proc = subprocess.Popen(sys.argv[2:], stdout=log, stderr=log, start_new_session=True)
        try:
            rc = proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            rc = "timeout"
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    deadline = time.monotonic() + 10
    while True:
        try:
            pid, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:  # no child left, not even a zombie
            break
        if pid == 0:
            if time.monotonic() > deadline:
                for child in children():
                    try:
                        os.kill(child, signal.SIGKILL)
                    except ProcessLookupError:
                        pass
            time.sleep(0.05)
    print(f"chromium exit status: {rc}", file=sys.stderr)
    sys.exit(0 if rc == 0 else 1)
""")


def screenshot(url: str, tmp_path: Path, *flags: str) -> np.ndarray:
    """Headless Chromium's 800 x 600 picture of a page (software WebGL), RGB in [0, 1]."""
    png = tmp_path / "shot.png"
    profile = tmp_path / "chromium-profile"
    shutil.rmtree(profile, ignore_errors=True)
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={profile}", f"--screenshot={png}", "--window-size=800,600",
           "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--hide-scrollbars", *flags, url]
    out = subprocess.run([sys.executable, "-c", REAPER, str(tmp_path / "chromium.log"), *cmd], timeout=120,
                         capture_output=True, text=True)
    assert out.returncode == 0 and png.exists(), (
        out.stderr + (tmp_path / "chromium.log").read_text(errors="replace")[-3000:])
    from PIL import Image

    img = np.asarray(Image.open(png).convert("RGB"), dtype=float) / 255
    assert img.shape == (600, 800, 3)
    return img


def orange_pixels(img: np.ndarray) -> np.ndarray:
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 0.45) & (b < 0.3) & (r > g + 0.15) & (g > 0.15)


needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="no chromium on PATH (apt-get install chromium): cannot render the scene")


@needs_chromium
def test_chromium_renders_the_arm(tmp_path, fig6a):
    plant, log = fig6a
    page = record_html(plant, log, tmp_path / "fig6a.html", rate=3.0)  # the animation ends after 1 s
    img = screenshot(page.as_uri(), tmp_path, "--virtual-time-budget=5000")
    h, w, _ = img.shape
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    orange = orange_pixels(img)
    green = (g > r + 0.2) & (g > b + 0.2)
    background = np.median(img, axis=1, keepdims=True)  # the gradient, row by row (the arm is a small part)
    drawn = np.abs(img - background).max(axis=2) > 0.08
    assert orange.sum() > 300, "no passive (orange) link in the picture"
    # where the arm is at the end of the run: base -> elbow (active, grey) -> tip (passive, orange)
    centre, position = default_camera(plant)
    eye = position - centre
    q = log.q[-1]
    base, elbow, tip = np.zeros(3), plant.frame_position(q, "link2"), plant.frame_position(q)
    for s in np.linspace(0.25, 0.8, 8):
        px = project(base + s * (elbow - base) - centre, eye, w, h)[0]
        assert window(drawn, px).mean() > 0.3, f"link1 not drawn at pixel {px}"
        px = project(elbow + s * (tip - elbow) - centre, eye, w, h)[0]
        assert window(orange, px).mean() > 0.3, f"link2 (passive, orange) not drawn at pixel {px}"
    px = project(elbow - centre, eye, w, h)[0]
    assert window(green, px, 6).sum() > 30, "no green (released) brake marker at the passive joint"
    px = project(np.array([-0.25, 0.25, 0.0]) - centre, eye, w, h)[0]
    assert window(drawn, px).mean() < 0.05, "the background is not plain where there is no arm"


@needs_chromium
def test_chromium_shows_the_live_scene(tmp_path, server, fig6a):
    plant, log = fig6a
    play(plant, log, viewer=server.visualizer(), rate=100.0)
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
