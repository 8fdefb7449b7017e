"""What the viewer's page adds to meshcat's: the controls open, a time readout, and how to replay, in words.

Meshcat's viewer closes its control panel when it starts (``viewer.gui.close()`` in its constructor), so a page
that wants it open has to open it after the viewer exists: :data:`PAGE_SCRIPT` does and closes the long "Scene"
tree; in the HTML export :data:`ANIMATIONS_SCRIPT` then opens "Animations" (play, pause, reset, the time scrubber,
the speed ``timeScale``). The same script draws the
time readout: the playback moves an empty scene node, :data:`CLOCK_PATH`, to (t, T, 0) where t is the simulated
time shown [s] and T the run's duration [s] (an animation track in the HTML export, a transform per frame in the live
viewer), and the page prints ``t = 1.234 s / 3.000 s`` from it on every rendered frame.

Both pages use it: the self-contained HTML export (:mod:`.html`) and the live viewer's page served by the local
server (:mod:`.server`, at the same ``/static/`` address as meshcat's own page).
"""

from __future__ import annotations

import numpy as np

__all__ = ["ANIMATIONS_SCRIPT", "CLOCK_PATH", "HTML_REPLAY_HELP", "LIVE_REPLAY_HELP", "PAGE_SCRIPT", "PAGE_STYLE",
           "clock_transform", "overlay_html"]

CLOCK_PATH = "/meshcat/uos_clock"
"""The empty scene node whose position is (simulated time [s], the run's duration [s], 0)."""

HTML_REPLAY_HELP = ("plays in a loop; Open Controls &rarr; Animations: pause, play, reset, drag <i>time</i>, "
                    "<i>timeScale</i> = speed; drag to turn, scroll to zoom")
"""What the exported page says about replaying (HTML)."""

LIVE_REPLAY_HELP = ("live from Python: <code>uos view LOG</code> replays in a loop (Ctrl-C stops), "
                    "<code>--rate</code> sets the speed; drag to turn, scroll to zoom")
"""What the live viewer's page says about replaying (HTML)."""

PAGE_STYLE = """
#uos-overlay { position: fixed; left: 8px; top: 8px; font: 13px sans-serif; color: #222; max-width: 60vw;
  background: rgba(255, 255, 255, 0.8); padding: 4px 8px; border-radius: 4px; pointer-events: none; }
#uos-time { font: bold 16px monospace; }
#uos-help { font-size: 11px; color: #444; }
"""
"""CSS of the overlay (time readout and replay help, top left)."""

ANIMATIONS_SCRIPT = """
(function () {
  var anim = (viewer.gui.__folders || {})["Animations"];
  if (anim) {
    anim.open();
    var sub = anim.__folders || {};
    if (sub["default"]) { sub["default"].open(); }
  }
})();
"""
"""Opens meshcat's "Animations" folder (the HTML export, after its animation is loaded). Not on the live page:
there is no animation there (the frames are streamed), and an open "Animations" folder without one stops
meshcat 0.3.2's rendering of the commands that arrive afterwards."""

PAGE_SCRIPT = """
(function () {
  viewer.gui.open();
  var folders = viewer.gui.__folders || {};
  if (folders["Scene"]) { folders["Scene"].close(); }
  var readout = document.getElementById("uos-time");
  var last = "";
  function clockNode() {  // looked up, never created: the scene's commands create it (live: when they arrive)
    var meshcat = viewer.scene_tree.children["meshcat"];
    return meshcat ? meshcat.children["uos_clock"] : undefined;
  }
  function tick() {
    var node = clockNode();
    if (node && readout) {
      var t = node.object.position.x, total = node.object.position.y;
      var text = "t = " + t.toFixed(3) + " s" + (total > 0 ? " / " + total.toFixed(3) + " s" : "");
      if (text !== last) { readout.textContent = text; last = text; }
    }
    window.requestAnimationFrame(tick);
  }
  window.requestAnimationFrame(tick);
})();
"""
"""Opens meshcat's controls after the viewer started (the long "Scene" tree closed), and updates the time readout
every frame from the clock node.

It expects a global ``viewer`` (``new MeshCat.Viewer(...)``) and an element ``#uos-time``."""


def overlay_html(title_html: str, help_html: str) -> str:
    """The overlay's markup: a title line, the time readout, the replay help (all already HTML-escaped)."""
    return (f'<div id="uos-overlay"><div>{title_html}</div><div id="uos-time">t = 0.000 s</div>'
            f'<div id="uos-help">{help_html}</div></div>')


def clock_transform(t_s: float, duration_s: float) -> np.ndarray:
    """The transform of :data:`CLOCK_PATH` at simulated time ``t_s`` of a run of ``duration_s`` [s]."""
    T = np.eye(4)
    T[0, 3], T[1, 3] = float(t_s), float(duration_s)
    return T
