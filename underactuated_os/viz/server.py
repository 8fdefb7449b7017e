"""A local-only meshcat server in a child process, stopped when this process exits: the live viewer's back end.

The viewer server (:class:`MeshcatServer`, :func:`start_viewer`) is meshcat's own web/ZMQ bridge run in a child
process, bound to 127.0.0.1 only (meshcat 0.3.2 listens on all interfaces by default) on free ports. It is shut
down when the parent exits: by an ``atexit`` hook, by a SIGTERM handler that then chains to the previous handler,
and, if the parent dies without running either (SIGKILL), by the child itself, which watches a pipe from the
parent and on Linux also asks for ``PR_SET_PDEATHSIG``. Two faults of the stock bridge are fixed there: its answer
to "wait" (block until a browser connects) left every later command unanswered with pyzmq >= 17, and a browser
closing during playback could leave a command unanswered.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ..exceptions import ViewerServerError
from ._lazy import import_meshcat

if TYPE_CHECKING:  # pragma: no cover
    import meshcat

__all__ = ["MeshcatServer", "start_viewer", "stop_viewer", "viewer_server"]

_SERVER_BOOT = "from underactuated_os.viz.server import _server_main; _server_main()"
"""What the child runs (``python -c``): :func:`_server_main`, with the arguments that follow."""


def _server_args(argv: Sequence[str]) -> tuple[int, bool]:
    """The server child's arguments ``--parent-pid PID [--pdeathsig]``, as (parent's PID, pdeathsig).

    These are the only arguments :class:`MeshcatServer` passes (argparse is kept to the command line, under
    ``underactuated_os.cli``). Anything else ends the child with exit code 2, as argparse would.
    """
    argv = list(argv)
    rest = [a for a in argv if a != "--pdeathsig"]
    if len(rest) == 1:
        rest = rest[0].split("=", 1)  # --parent-pid=PID
    if len(rest) == 2 and rest[0] == "--parent-pid":
        with contextlib.suppress(ValueError):
            return int(rest[1]), "--pdeathsig" in argv
    sys.stderr.write(f"usage: underactuated_os meshcat server --parent-pid PID [--pdeathsig]; got {argv}\n")
    raise SystemExit(2)


def _server_main(argv: Sequence[str] | None = None) -> None:  # pragma: no cover - runs in the child process
    """Entry point of the server child: meshcat's bridge bound to 127.0.0.1 on free ports.

    Prints ``zmq_url=...`` and ``web_url=...`` on stdout, then serves until stdin reaches end of file (the parent
    is gone), a SIGTERM, or, with ``--pdeathsig`` on Linux, the death of the parent thread that started it.
    """
    parent_pid, pdeathsig = _server_args(sys.argv[1:] if argv is None else argv)
    if pdeathsig and sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before we could watch it
        os._exit(0)

    def watch_parent():
        with contextlib.suppress(OSError, ValueError):
            while os.read(0, 4096):
                pass
        os._exit(0)

    threading.Thread(target=watch_parent, name="parent-watch", daemon=True).start()

    import tornado.httpserver
    import tornado.netutil
    import tornado.web
    import tornado.websocket
    import zmq
    from meshcat.servers import zmqserver

    class LivePage(tornado.web.RequestHandler):
        """The live viewer's page (:func:`live_page`), instead of meshcat's bare one."""

        def get(self):
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.set_header("Cache-Control", "no-store")
            self.write(live_page())

    class LocalBridge(zmqserver.ZMQWebSocketBridge):
        """Meshcat's bridge with its web server bound to 127.0.0.1 (the stock one listens on every interface)."""

        def make_app(self):
            app = super().make_app()
            # our page at meshcat's address (/static/): meshcat's viewer, its controls open, the time readout
            app.add_handlers(r".*", [(r"/static/", LivePage)])

            def listen(port, address=None, **kwargs):
                server = tornado.httpserver.HTTPServer(app, **kwargs)
                sockets = tornado.netutil.bind_sockets(port, address="127.0.0.1")
                server.add_sockets(sockets)
                app.uos_port = sockets[0].getsockname()[1]
                return server

            app.listen = listen
            return app

        def wait_for_websockets(self):
            # The stock bridge answers "wait" on the raw socket from a timer, outside of its ZMQStream: with pyzmq
            # >= 17 the stream then misses the next request (edge-triggered events) and every later command hangs.
            if self.websocket_pool:
                self.zmq_stream.send(b"ok")
            else:
                self.ioloop.call_later(0.1, self.wait_for_websockets)

        def forward_to_websockets(self, frames):
            # The stock bridge lets a browser that just closed raise here: the command is then never answered and
            # the client waits forever. Drop such a browser instead.
            data = frames[2]
            for websocket in list(self.websocket_pool):
                try:
                    websocket.write_message(data, binary=True)
                except tornado.websocket.WebSocketClosedError:
                    self.websocket_pool.discard(websocket)

    bridge = LocalBridge(zmq_url="tcp://127.0.0.1:*", host="127.0.0.1", port=0)
    bridge.zmq_url = bridge.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)
    bridge.fileserver_port = bridge.app.uos_port
    bridge.web_url = f"http://127.0.0.1:{bridge.fileserver_port}/static/"
    sys.stdout.write(f"zmq_url={bridge.zmq_url}\nweb_url={bridge.web_url}\n")
    sys.stdout.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # nobody reads our stdout any more: never block on a full pipe
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115
    bridge.run()


def live_page() -> str:
    """The live viewer's page: meshcat's viewer connected to this server's websocket, with the page's additions
    (:mod:`.page`: the controls open, the time readout of the playback, how to replay).
    """
    from .page import LIVE_REPLAY_HELP, PAGE_SCRIPT, PAGE_STYLE, overlay_html

    return f"""<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>MeshCat: underactuated_os live viewer</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
{PAGE_STYLE}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{overlay_html("underactuated_os live viewer", LIVE_REPLAY_HELP)}
<script type="text/javascript" src="main.min.js"></script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
try {{ viewer.connect(); }} catch (e) {{ console.info("Not connected to MeshCat websocket server: ", e); }}
</script>
<script>
{PAGE_SCRIPT}
</script>
</body>
</html>
"""


class MeshcatServer:
    """A meshcat server in a child process, bound to 127.0.0.1 on free ports, stopped when this process exits.

    Attributes:
        pid: the child's process id.
        zmq_url: where meshcat clients connect (``tcp://127.0.0.1:PORT``).
        web_url: where a browser opens the viewer (``http://127.0.0.1:PORT/static/``).
        port: the web port.
    """

    def __init__(self, *, timeout_s: float = 30.0):
        import_meshcat()
        env = dict(os.environ)
        package_parent = str(Path(__file__).resolve().parents[2])  # the directory that holds underactuated_os/
        env["PYTHONPATH"] = os.pathsep.join(p for p in (package_parent, env.get("PYTHONPATH", "")) if p)
        cmd = [sys.executable, "-u", "-c", _SERVER_BOOT, "--parent-pid", str(os.getpid())]
        if threading.current_thread() is threading.main_thread():
            cmd.append("--pdeathsig")  # tied to the thread that forks: only safe from the main thread
        self._stderr = tempfile.TemporaryFile()
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr,
                                      env=env, close_fds=True)
        self.pid = self._proc.pid
        self._owner = os.getpid()  # a forked copy of this process must not stop our server
        self._visualizers: list = []
        _SERVERS.add(self)
        _install_exit_handlers()
        try:
            lines = self._read_urls(timeout_s)
        except BaseException:
            self.close()
            raise
        self.zmq_url = lines["zmq_url"]
        self.web_url = lines["web_url"]
        self.port = int(self.web_url.rsplit(":", 1)[1].split("/", 1)[0])

    def _read_urls(self, timeout_s: float) -> dict[str, str]:
        fd = self._proc.stdout.fileno()
        buf = b""
        deadline = time.monotonic() + timeout_s
        while buf.count(b"\n") < 2:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ViewerServerError(f"the meshcat server did not start within {timeout_s} s{self._errors()}")
            ready, _, _ = select.select([fd], [], [], min(remaining, 0.5))
            if ready:
                chunk = os.read(fd, 4096)
                if not chunk:
                    self._proc.wait(timeout=5)
                    raise ViewerServerError(
                        f"the meshcat server exited with code {self._proc.returncode}{self._errors()}")
                buf += chunk
        out = {}
        for line in buf.decode().splitlines():
            key, _, value = line.partition("=")
            out[key.strip()] = value.strip()
        if "zmq_url" not in out or "web_url" not in out:
            raise ViewerServerError(f"unexpected output of the meshcat server: {buf!r}{self._errors()}")
        return out

    def _errors(self) -> str:
        with contextlib.suppress(OSError, ValueError):
            self._stderr.seek(0)
            text = self._stderr.read().decode(errors="replace").strip()
            if text:
                return f":\n{text[-2000:]}"
        return ""

    @property
    def alive(self) -> bool:
        """Whether the server process is running."""
        return self._proc.poll() is None

    def visualizer(self) -> meshcat.Visualizer:
        """A new ``meshcat.Visualizer`` connected to this server (its requests time out after 30 s)."""
        mc = import_meshcat()
        import zmq

        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL
            vis = mc.Visualizer(zmq_url=self.zmq_url)
        sock = vis.window.zmq_socket
        sock.setsockopt(zmq.LINGER, 0)
        sock.setsockopt(zmq.RCVTIMEO, 30_000)
        sock.setsockopt(zmq.SNDTIMEO, 30_000)
        self._visualizers.append(vis)
        return vis

    def close(self, timeout_s: float = 5.0) -> None:
        """Stop the server (SIGTERM, then SIGKILL after ``timeout_s``) and close its clients' sockets.

        In a forked child of the process that started it, only forget it (the server is the parent's).
        """
        if os.getpid() != self._owner:
            _SERVERS.discard(self)
            return
        for vis in self._visualizers:
            with contextlib.suppress(Exception):
                vis.window.zmq_socket.close(linger=0)
        self._visualizers.clear()
        proc = self._proc
        with contextlib.suppress(OSError):
            proc.stdin.close()  # the child's pipe watch ends it too
        if proc.poll() is None:
            with contextlib.suppress(OSError):
                proc.terminate()
            try:
                proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        with contextlib.suppress(OSError):
            proc.stdout.close()
        with contextlib.suppress(OSError):
            self._stderr.close()
        _SERVERS.discard(self)

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "running" if self.alive else "stopped"
        return f"MeshcatServer(pid={self.pid}, web_url={getattr(self, 'web_url', None)!r}, {state})"


_SERVERS: set[MeshcatServer] = set()
_SHARED: dict[str, MeshcatServer] = {}
_HANDLERS = {"atexit": False, "sigterm": False}
_LOCK = threading.Lock()


def _close_all_servers() -> None:
    for server in list(_SERVERS):
        with contextlib.suppress(Exception):
            server.close()
    _SHARED.clear()


def _install_exit_handlers() -> None:
    """Install an atexit hook and a SIGTERM handler (main thread only) that stop the servers, then chain."""
    if not _HANDLERS["atexit"]:
        atexit.register(_close_all_servers)
        _HANDLERS["atexit"] = True
    if _HANDLERS["sigterm"] or threading.current_thread() is not threading.main_thread():
        return
    previous = signal.getsignal(signal.SIGTERM)

    def on_sigterm(signum, frame):
        _close_all_servers()
        if callable(previous):
            previous(signum, frame)
        elif previous == signal.SIG_IGN:
            return
        else:  # the default action: die of the signal, as without this handler
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)

    signal.signal(signal.SIGTERM, on_sigterm)
    _HANDLERS["sigterm"] = True


def start_viewer(*, open_browser: bool = False) -> tuple[meshcat.Visualizer, str]:
    """Start the package's meshcat server (or reuse the running one) and connect a visualizer to it.

    The server listens on 127.0.0.1 only, on free ports, and stops when this process exits (also on SIGTERM).

    Args:
        open_browser: open the viewer's URL in the default web browser.

    Returns:
        (visualizer, url): a ``meshcat.Visualizer`` and the URL to open in a browser.

    Raises:
        ViewerServerError: the server could not be started.
        ImportError: meshcat is not installed.
    """
    with _LOCK:
        server = _SHARED.get("server")
        if server is None or not server.alive:
            server = MeshcatServer()
            _SHARED["server"] = server
    vis = server.visualizer()
    if open_browser:
        import webbrowser

        webbrowser.open(server.web_url, new=2)
    return vis, server.web_url


def viewer_server() -> MeshcatServer | None:
    """The server started by :func:`start_viewer`, if any."""
    return _SHARED.get("server")


def stop_viewer() -> None:
    """Stop the server started by :func:`start_viewer` (it is stopped at exit anyway)."""
    server = _SHARED.pop("server", None)
    if server is not None:
        server.close()
