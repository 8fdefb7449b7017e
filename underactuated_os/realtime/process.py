"""The virtual arm in a child process (``python -m underactuated_os virtual-arm ...``) that dies with its parent.

:class:`VirtualArmProcess` starts it, reads the port it listens on from its first line of output, and stops it
(SIGTERM, then SIGKILL after a grace period) on :meth:`~VirtualArmProcess.stop` or at the end of a ``with`` block.
The child is given ``--parent-pid``: it asks the kernel for SIGKILL when its parent dies and watches the parent
(:func:`underactuated_os.studies.robustness.workers.die_with_parent`), so a parent killed by SIGKILL leaves no
virtual arm running.
"""

from __future__ import annotations

import os
import re
import select
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ..exceptions import VirtualArmError

__all__ = ["VirtualArmProcess"]

_LISTENING = re.compile(rb"listening on 127\.0\.0\.1:(\d+)")


class VirtualArmProcess:
    """``uos virtual-arm ROBOT`` in a child process.

    Args:
        robot: the robot source (a bundled arm, a URDF path, an example-robot-data name).
        passive: the passive joints (default: the robot's spec).
        period_s: the plant's period [s].
        startup_timeout_s: how long to wait for the child to listen [s].
        **options: more ``uos virtual-arm`` options by name (``loss=0.1`` is ``--loss 0.1``; True is a flag).
    """

    def __init__(self, robot: str = "arai2dof", *, passive=None, period_s: float = 0.002,
                 startup_timeout_s: float = 30.0, **options):
        self.robot = str(robot)
        self.passive = passive
        self.period_s = float(period_s)
        self.startup_timeout_s = float(startup_timeout_s)
        self.options = options
        self.proc: subprocess.Popen | None = None
        self.port: int | None = None
        self._stderr = None

    def command(self) -> list[str]:
        """The child's command line."""
        cmd = [sys.executable, "-m", "underactuated_os", "virtual-arm", self.robot, "--port", "0",
               "--period", repr(self.period_s), "--parent-pid", str(os.getpid())]
        if self.passive:
            cmd += ["--passive", *map(str, self.passive)]
        for name, value in self.options.items():
            if value is None or value is False:
                continue
            flag = "--" + name.replace("_", "-")
            if value is True:
                cmd.append(flag)
            elif isinstance(value, list | tuple):
                cmd += [flag, *map(str, value)]
            else:
                cmd += [flag, str(value)]
        return cmd

    @property
    def pid(self) -> int | None:
        return None if self.proc is None else self.proc.pid

    def start(self) -> int:
        """Start the child and return its UDP port.

        Raises:
            VirtualArmError: it exited or did not listen within ``startup_timeout_s`` (its error output is quoted).
        """
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[2])  # the directory holding this copy of the package
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        self._stderr = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(self.command(), stdout=subprocess.PIPE, stderr=self._stderr,
                                     stdin=subprocess.DEVNULL, env=env)
        end = time.monotonic() + self.startup_timeout_s
        line = b""
        while time.monotonic() < end:
            ready, _, _ = select.select([self.proc.stdout], [], [], 0.1)
            if ready:
                chunk = os.read(self.proc.stdout.fileno(), 4096)
                if not chunk:
                    break
                line += chunk
                found = _LISTENING.search(line)
                if found:
                    self.port = int(found.group(1))
                    return self.port
            elif self.proc.poll() is not None:
                break
        err = self._error_text()
        self.stop()
        raise VirtualArmError(f"the virtual arm did not start ({' '.join(self.command()[3:])}): "
                              f"{err or 'no output within ' + str(self.startup_timeout_s) + ' s'}")

    def _error_text(self) -> str:
        if self._stderr is None:
            return ""
        self._stderr.seek(0)
        return " ".join(self._stderr.read().decode(errors="replace").split())[-800:]

    def stop(self, grace_s: float = 3.0) -> int | None:
        """End the child (SIGTERM, SIGKILL after ``grace_s`` [s]); returns its exit status."""
        proc = self.proc
        if proc is None:
            return None
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(grace_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if proc.stdout is not None:
            proc.stdout.close()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None
        return proc.returncode

    def __enter__(self) -> VirtualArmProcess:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
