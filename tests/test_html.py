"""The self-contained HTML export (viz/html.py), its headless Chromium render, and ``uos view --html``."""

from __future__ import annotations

import argparse
import re

import numpy as np
import pinocchio as pin
import pytest

umsgpack = pytest.importorskip("umsgpack")
pytest.importorskip("meshcat")

from support.chromium import needs_chromium, orange_pixels, project, screenshot, window  # noqa: E402 - after the skips
from support.meshcat import ORANGE, by_path, clips, decode_html, frame_samples, object_colour  # noqa: E402

from underactuated_os.cli.view import add_view_command  # noqa: E402
from underactuated_os.viz import VisualizationError, record_html, scene_camera  # noqa: E402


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


@needs_chromium
def test_chromium_renders_the_arm(tmp_path, fig6a):
    plant, log = fig6a
    page = record_html(plant, log, tmp_path / "fig6a.html", rate=3.0, loop=False)  # it ends after 1 s
    img = screenshot(page.as_uri(), tmp_path, "--virtual-time-budget=5000")
    h, w, _ = img.shape
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    orange = orange_pixels(img)
    green = (g > r + 0.2) & (g > b + 0.2)
    background = np.median(img, axis=1, keepdims=True)  # the gradient, row by row (the arm is a small part)
    drawn = np.abs(img - background).max(axis=2) > 0.08
    assert orange.sum() > 300, "no passive (orange) link in the picture"
    # where the arm is at the end of the run: base -> elbow (active, grey) -> tip (passive, orange)
    centre, position, _ = scene_camera(plant, log)  # the camera frames the run's motion (issue 18)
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
