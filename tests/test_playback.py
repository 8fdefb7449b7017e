"""Live playback in a meshcat viewer (viz/playback.py): real time, a browser that comes and goes, several robots."""

from __future__ import annotations

import contextlib
import threading
import time

import numpy as np
import pinocchio as pin
import pytest

umsgpack = pytest.importorskip("umsgpack")
pytest.importorskip("meshcat")

from support.meshcat import ORANGE, by_path, decode_server_scene, matrix, object_colour, synthetic_log  # noqa: E402 - after the skips

from underactuated_os.viz import play  # noqa: E402
from underactuated_os.viz.scene import DEFAULT_FPS  # noqa: E402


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


def test_play_waits_for_a_browser_that_may_leave(server, arai):
    """A browser connects after the scene is drawn, then leaves mid-playback: the playback goes on to the end."""
    import asyncio

    import tornado.websocket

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


def test_play_several_robots_in_one_scene(server, arai, planar3):
    vis = server.visualizer()
    play([(arai, synthetic_log(arai, 0.3)), (planar3, synthetic_log(planar3, 0.4))], viewer=vis, rate=5.0)
    objects = by_path(decode_server_scene(vis.static_html()), "set_object")
    assert "/meshcat/uos/arai2dof/visuals/link2_0" in objects and "/meshcat/uos/planar3/visuals/link3_0" in objects
