"""Headless Chromium pictures of meshcat pages (software WebGL), and where a world point lands in them."""

from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="no chromium on PATH (apt-get install chromium): cannot render the scene")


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
