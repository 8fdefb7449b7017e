"""What a reader gets from a playback without asking (issue 18, item 2): the HTML loops with meshcat's controls
open on "Animations", a time readout, a line on how to replay; the camera frames the motion; the floor grid is
shrunk to it; the reference's path is drawn; the live viewer's page has the same; ``uos view`` says how to replay.
"""

from __future__ import annotations

import re
import subprocess
import sys
import urllib.request

import numpy as np
import pinocchio as pin
import pytest
from support.chromium import CHROMIUM, REAPER, needs_chromium, orange_pixels, project, screenshot
from support.meshcat import by_path, clips, decode_html, matrix, unpack

pytest.importorskip("meshcat")

from underactuated_os.viz import play, record_html, scene_camera, scene_commands  # noqa: E402
from underactuated_os.viz.camera import CAMERA_FOV_DEG  # noqa: E402
from underactuated_os.viz.page import ANIMATIONS_SCRIPT, CLOCK_PATH, PAGE_SCRIPT  # noqa: E402


def _set_animation(commands: list[dict]) -> dict:
    anims = [c for c in commands if c.get("type") == "set_animation"]
    assert len(anims) == 1
    return anims[0]


def test_html_loops_with_the_controls_open_and_a_clock(tmp_path, fig6a):
    plant, log = fig6a
    text = record_html(plant, log, tmp_path / "run.html", fps=10).read_text()
    commands = decode_html(text)
    options = _set_animation(commands)["options"]
    assert options["play"] is True and options["repetitions"] == float("inf")  # loops by default
    once = decode_html(record_html(plant, log, tmp_path / "once.html", fps=10, loop=False).read_text())
    assert _set_animation(once)["options"]["repetitions"] == 1
    # the page opens the controls after meshcat closed them, and has the readout and the replay help
    assert PAGE_SCRIPT.strip() in text and ANIMATIONS_SCRIPT.strip() in text and 'id="uos-time"' in text
    assert "gui.open()" in text and "viewer.gui.close();" not in text.split(ANIMATIONS_SCRIPT.strip())[1]
    assert "Animations" in text and "reset" in text and "loop" in text
    closed = record_html(plant, log, tmp_path / "closed.html", fps=10, controls_open=False).read_text()
    assert "viewer.gui.close();" in closed.split(ANIMATIONS_SCRIPT.strip())[1]
    # the clock's x is the simulated time: 0 at the first frame, the log's duration at the last
    clock = clips(commands)[CLOCK_PATH]["position"]
    keys = clock["keys"]
    duration = float(log.t[-1] - log.t[0])
    assert [k["value"][0] for k in keys] == pytest.approx([0.0, duration], abs=1e-12)
    assert [k["value"][1] for k in keys] == pytest.approx([duration, duration], abs=1e-12)
    assert keys[-1]["time"] == pytest.approx(duration * 10)  # in frames of the 10 fps clip, as the arm's tracks


def test_camera_frames_the_motion_and_the_grid_is_shrunk(fig6a):
    plant, log = fig6a
    commands = unpack(scene_commands(plant, log, fps=10))
    transforms = by_path(commands, "set_transform")
    centre, position, radius = scene_camera(plant, log, fps=10)
    np.testing.assert_allclose(matrix(transforms["/meshcat/uos"])[:3, 3], -centre,
                               atol=1e-12)
    eye = position - centre
    # every joint and the tip, at every logged posture, is inside an 800 x 600 picture and left of the control
    # panel (the right 245 px), and the arm fills a good part of the height
    data = plant.model.createData()
    pts = []
    for q in log.q[:: max(1, len(log.q) // 50)]:
        pin.framesForwardKinematics(plant.model, data, q)
        pts += [f.translation for f in data.oMf]
    px = project(np.array(pts) - centre, eye, 800, 600, CAMERA_FOV_DEG)
    assert px[:, 0].min() > 0 and px[:, 0].max() < 800 - 245 and px[:, 1].min() > 0 and px[:, 1].max() < 600
    assert np.ptp(px[:, 1]) > 0.25 * 600 or np.ptp(px[:, 0]) > 0.4 * 555
    # meshcat's 20 m grid is shrunk to 3 radii (no line runs to the horizon), on the floor; the axes are hidden
    grid = matrix(transforms["/Grid"])
    np.testing.assert_allclose(np.diag(grid)[:3], 3 * radius / 20.0, rtol=1e-12)
    assert grid[2, 3] == pytest.approx(-centre[2], abs=1e-12)
    props = [c for c in commands if c.get("type") == "set_property" and c["path"] == "/Axes"]
    assert props and props[-1]["value"] is False


def test_the_reference_path_is_drawn_when_no_path_is_given(arai, fig6a):
    plant, log = fig6a
    objects = by_path(unpack(scene_commands(plant, log, fps=10)), "set_object")
    line = objects["/meshcat/uos/arai2dof/path"]["object"]
    packed = line["geometries"][0]["data"]["attributes"]["position"]["array"]  # a Float32Array (msgpack ext)
    pos = np.frombuffer(packed.data, dtype=np.float32).reshape(-1, 3)
    # the step reference: y (active) is 0.05 m from the start; x (passive) is the measured tip's, which moves
    np.testing.assert_allclose(pos[:, 1], 0.05, atol=1e-7)
    tips = np.array([plant.frame_position(q) for q in log.q])
    assert np.ptp(pos[:, 0]) > 1e-3
    assert pos[:, 0].min() == pytest.approx(tips[:, 0].min(), abs=1e-6)
    assert pos[:, 0].max() == pytest.approx(tips[:, 0].max(), abs=1e-6)


def _dump_dom(url: str, tmp_path, budget_ms: int) -> str:
    """The page's DOM after its scripts ran for ``budget_ms`` of virtual time (headless Chromium, reaped)."""
    log = tmp_path / "dom.log"
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-sync",
           "--disable-background-networking", "--disable-component-update", f"--user-data-dir={tmp_path / 'prof'}",
           "--use-angle=swiftshader", "--enable-unsafe-swiftshader", f"--virtual-time-budget={budget_ms}",
           "--window-size=800,600", "--dump-dom", url]
    out = subprocess.run([sys.executable, "-c", REAPER, str(log), *cmd], timeout=120, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr + log.read_text(errors="replace")[-2000:]
    return log.read_text(errors="replace")


@needs_chromium
def test_chromium_shows_the_controls_open_and_the_time_running(tmp_path, fig6a):
    plant, log = fig6a
    page = record_html(plant, log, tmp_path / "run.html", fps=10)
    dom = _dump_dom(page.as_uri(), tmp_path, 2500)
    m = re.search(r'<div id="uos-time">t = ([0-9.]+) s / ([0-9.]+) s</div>', dom)
    assert m, "no time readout in the page"
    assert float(m.group(2)) == pytest.approx(float(log.t[-1]), abs=1e-3)
    assert 0.0 < float(m.group(1)) <= float(m.group(2))  # the clock has moved: the animation plays
    main = dom[dom.index('class="dg main'):]
    assert not main.split(">", 2)[1].startswith("<ul class=\"closed\""), "the control panel is closed"
    assert re.search(r'<ul>\s*<li class="title">Animations</li>', main) or "Animations" in main
    assert "Close Controls" in main  # dat.GUI's button reads "Close Controls" while the panel is open


def test_live_viewer_page_has_the_readout_and_opens_the_controls(server):
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    with opener.open(server.web_url, timeout=10) as r:
        page = r.read().decode()
    assert "MeshCat.Viewer" in page and 'src="main.min.js"' in page and "viewer.connect()" in page
    assert PAGE_SCRIPT.strip() in page and 'id="uos-time"' in page and "uos view" in page
    assert ANIMATIONS_SCRIPT.strip() not in page  # no animation there: an open, empty folder stops the rendering
    with opener.open(server.web_url + "main.min.js", timeout=10) as r:  # meshcat's script is still served
        assert r.status == 200 and len(r.read()) > 100_000


@needs_chromium
def test_chromium_shows_the_live_scene_framed(tmp_path, server, fig6a):
    """The live page (with its script) still applies every command: the arm fills the frame (it was ~1200 orange
    pixels with meshcat's default framing, ~5000 with the run's), as in the HTML export."""
    plant, log = fig6a
    vis = server.visualizer()
    vis.delete()
    play(plant, log, viewer=vis, rate=100.0)
    counts = []
    for i, wait_ms in enumerate((3000, 8000, 20000)):  # a loaded machine may need longer for the websocket
        run_dir = tmp_path / f"try{i}"
        run_dir.mkdir()
        counts.append(int(orange_pixels(screenshot(server.web_url, run_dir, f"--timeout={wait_ms}")).sum()))
        if counts[-1] > 3000:
            break
    assert counts[-1] > 3000, f"the live viewer does not frame the arm (orange pixels per try: {counts})"


def test_view_says_how_to_replay(tmp_path, fig6a, capsys):
    from underactuated_os.cli.main import main

    plant, log = fig6a
    npz = log.save_npz(tmp_path / "fig6a.npz")
    assert main(["view", str(npz), "--html", str(tmp_path / "v.html"), "--fps", "5"]) == 0
    out = capsys.readouterr().out
    assert "in a loop" in out and "Animations" in out and "reset" in out
    commands = decode_html((tmp_path / "v.html").read_text())
    assert _set_animation(commands)["options"]["repetitions"] == float("inf")
    assert main(["view", str(npz), "--html", str(tmp_path / "o.html"), "--fps", "5", "--once"]) == 0
    assert _set_animation(decode_html((tmp_path / "o.html").read_text()))["options"]["repetitions"] == 1
