"""meshcat is imported only when a viewer is used (viz/_lazy.py), and its absence is explained."""

from __future__ import annotations

import subprocess
import sys

import pytest

umsgpack = pytest.importorskip("umsgpack")
pytest.importorskip("meshcat")

from underactuated_os.viz import record_html  # noqa: E402


def test_meshcat_is_imported_lazily_and_its_absence_explained(monkeypatch, fig6a, tmp_path):
    code = ("import sys, underactuated_os.viz, underactuated_os.viz.playback, underactuated_os.viz.html, "
            "underactuated_os.viz.server, underactuated_os.cli.view; print('meshcat' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "False"
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(ImportError, match="pip install meshcat"):
        record_html(*fig6a, tmp_path / "x.html")
