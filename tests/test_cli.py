"""The ``uos`` command line (cli/): help, info, errors, simulate on every engine. The paper's reproduction is in
test_paper.py; the study commands are tested with their studies (test_robustness.py, test_opcount.py) and
``uos view`` with the HTML export (test_html.py)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from underactuated_os.cli.main import main


def test_help_lists_subcommands():
    out = subprocess.run([sys.executable, "-m", "underactuated_os", "--help"], capture_output=True, text=True,
                         check=True).stdout
    for cmd in ("info", "list", "reproduce", "simulate", "view", "robustness", "bench"):
        assert cmd in out


def test_info(capsys):
    assert main(["info", "arai2dof"]) == 0
    out = capsys.readouterr().out
    assert "joint2" in out and "passive" in out and "0.24" in out


def test_error_exit_code(capsys):
    assert main(["info", "no_such_robot"]) == 2  # a usage error (issue 15: exit 2 for bad input, 1 for failed runs)
    assert "Unknown robot" in capsys.readouterr().err


def test_simulate_planar3(tmp_path, capsys):
    assert main(["simulate", "planar3", "--duration", "0.5", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "simulate.npz").exists() and (tmp_path / "simulate.png").exists()


@pytest.mark.parametrize("engine", ["pinocchio", "mujoco", "compiled"])
def test_simulate_any_arm_on_every_engine(tmp_path, capsys, engine):
    assert main(["simulate", "ur5", "--engine", engine, "--duration", "0.6", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "wrist_3_joint" in out and engine in out
    from underactuated_os import SimulationLog

    log = SimulationLog.load(tmp_path / "simulate.npz")
    assert np.abs(log.error[-1]).max() < 1e-3
    assert log.meta["engine"] == {"pinocchio": "pinocchio", "mujoco": "mujoco",
                                  "compiled": "pinocchio, compiled plant"}[engine]
