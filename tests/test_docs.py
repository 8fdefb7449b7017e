"""The documentation (issue 18, item 4): the tutorial notebook runs under nbmake, the mkdocs site with the API
reference builds offline without a warning, the glossary defines the paper's terms, the README points to the rest.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TUTORIAL = ROOT / "docs" / "tutorial.py"


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env["MPLBACKEND"] = "Agg"
    env["UOS_QUIET"] = "1"
    return env


def test_tutorial_is_a_jupytext_percent_notebook():
    jupytext = pytest.importorskip("jupytext")
    nb = jupytext.read(TUTORIAL)
    kinds = [c.cell_type for c in nb.cells]
    assert kinds.count("markdown") >= 6 and kinds.count("code") >= 8
    assert nb.metadata["jupytext"]["text_representation"]["format_name"] == "percent"
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    for call in ("load_robot(urdf_path", "uos.advise(", "uos.simulate(", "plot_response(", "record_html(",
                 "uos.Stack(", "JointCoordinates(", "active_rows"):
        assert call in code, call
    assert "<robot name=" in code  # the user's own URDF is written in the tutorial


def test_tutorial_runs_under_nbmake(tmp_path):
    jupytext = pytest.importorskip("jupytext")
    pytest.importorskip("nbmake")
    pytest.importorskip("ipykernel")
    notebook = tmp_path / "tutorial.ipynb"
    jupytext.write(jupytext.read(TUTORIAL), notebook)
    proc = subprocess.run([sys.executable, "-m", "pytest", "--nbmake", "-p", "no:cacheprovider", "-o", "addopts=",
                           "-q", notebook.name], cwd=tmp_path, env=_env(), capture_output=True, text=True,
                          timeout=240)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert re.search(r"\b1 passed\b", proc.stdout), proc.stdout[-2000:]
    out = tmp_path / "tutorial_out"
    for name in ("my_arm.urdf", "my_arm_move.png", "my_arm_move.npz", "my_arm_move.csv", "my_arm_move.html"):
        assert (out / name).stat().st_size > 0, name
    import underactuated_os as uos

    log = uos.SimulationLog.load(out / "my_arm_move.npz")
    robot = uos.load_robot(out / "my_arm.urdf", passive=["elbow"])
    assert list(log.joint_names) == list(robot.joint_names) and list(log.active_joints) == ["shoulder", "wrist"]
    # the tutorial's move: the active components ended within 1e-6 of where they started + 0.02
    assert abs(log.error[-1]).max() < 1e-6 and abs(log.x_des[-1] - log.x_des[0] - 0.02).max() < 1e-12


GLOSSARY_TERMS = ("Active joint", "Passive joint", "Active components", "Passive components", "H_p",
                  "Dynamic singularity", "Coupling measure", "Auxiliary coordinates", "Extended Jacobian", "Brake",
                  "Point-to-point control", "Singularity policy")


def test_glossary_defines_the_papers_terms():
    text = (ROOT / "docs" / "glossary.md").read_text()
    heads = re.findall(r"^\*\*([^*]+)\*\*", text, re.M)
    for term in GLOSSARY_TERMS:
        assert any(term in h for h in heads), term
    assert "(z)" in text and "det(M_p H_p) = 0" in text


def test_readme_is_short_and_its_links_exist():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) < 120
    links = re.findall(r"\]\(([^)#]+)\)", readme)
    local = [x for x in links if "://" not in x]
    assert {"docs/tutorial.md", "docs/usage.md", "docs/glossary.md"} <= set(local)
    for link in local:
        assert (ROOT / link).exists(), link
    for moved in ("## Bad input", "## Sizes, worker processes", "<!-- bench:start -->", "## The control law"):
        # the README's former sections are kept in docs/, not lost
        assert moved not in readme and any(moved in p.read_text() for p in (ROOT / "docs").glob("*.md")), moved


def test_mkdocs_builds_offline_without_warnings(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    site = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)], cwd=ROOT,
                          env=_env(), capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "WARNING" not in proc.stderr, proc.stderr[-4000:]
    import underactuated_os as uos

    model = (site / "api" / "model" / "index.html").read_text()
    assert uos.load_robot.__doc__.strip().splitlines()[0] in model
    simulation = (site / "api" / "simulation" / "index.html").read_text()
    assert "event_lines" in simulation and uos.simulate.__doc__.strip().splitlines()[0][:40] in simulation
    assert "my_arm" in (site / "tutorial" / "index.html").read_text()  # the tutorial's code is on its page
    page = (site / "index.html").read_text()
    assert not re.search(r"<(?:script|link)[^>]+(?:src|href)=\"https?://", page)  # nothing fetched from outside
