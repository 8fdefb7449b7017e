"""The command line under bad input and unusable paths (cli/main.py, cli/common.py): one line on stderr, never a
traceback; exit 2 for bad input, 1 for a failed run, 141 when the reader of the output went away; ``--debug``
shows the traceback (issue 15, items 2 and 7)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import underactuated_os as uos
from underactuated_os.cli.main import main

ROOT = Path(__file__).resolve().parents[1]


def _uos(*args, stdout=subprocess.PIPE):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "underactuated_os", *args], stdout=stdout, stderr=subprocess.PIPE,
                          text=True, env=env, timeout=120)


def _one_line_error(err: str) -> str:
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("uos: error: "), err
    return lines[0]


@pytest.fixture(scope="module")
def saved_log(tmp_path_factory):
    """A short run's log (.npz) and a truncated copy of it."""
    d = tmp_path_factory.mktemp("logs")
    robot = uos.load_robot("arai2dof")
    ctrl = uos.OperationalSpaceController(robot, uos.Cartesian(robot), ["x"])
    q0 = robot.configuration([-0.84, 1.68])
    log = uos.simulate(robot, ctrl, q0, None, 0.02, reference=uos.Step(uos.Cartesian(robot).value(q0)[:1]))
    npz = log.save_npz(d / "run.npz")
    truncated = d / "truncated.npz"
    truncated.write_bytes(npz.read_bytes()[:700])
    return npz, truncated


@pytest.mark.parametrize("make_args,match", [
    (lambda t: ["reproduce", "--out", "/proc/uos_x", "--only", "fig6a"], "--out = '/proc/uos_x'"),
    (lambda t: ["reproduce", "--out", str(t / "afile"), "--only", "fig6a"], "not a directory"),
    (lambda t: ["simulate", "--out", str(t / "afile"), "--duration", "0.1"], "not a directory"),
    (lambda t: ["models", "--out", str(t / "afile")], "not a directory"),
    (lambda t: ["bench", "--plot", "/proc/uos_x/a.png"], "--plot"),
    (lambda t: ["bench", "--readme", str(t / "missing.md")], "no such file"),
    (lambda t: ["bench", "--readme", str(t / "afile")], "bench:start"),
    (lambda t: ["opcount", "--markdown", str(t)], "is a directory"),
    (lambda t: ["advise", "--plot", str(t)], "is a directory"),
    (lambda t: ["info", "no_such_robot"], "Unknown robot"),
    (lambda t: ["info", str(t / "afile")], "Could not parse URDF"),
    (lambda t: ["info", "arai2dof", "--payload-kg", "nan"], "Payload.mass"),
    (lambda t: ["robustness", "--scheduler", "not an address", "--n", "1", "--out", str(t / "r")], "--scheduler"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, make_args, match):
    (tmp_path / "afile").write_text("not a URDF, not a README")
    assert main(make_args(tmp_path)) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert match in line


def test_view_bad_logs(tmp_path, capsys, saved_log):
    npz, truncated = saved_log
    assert main(["view", str(truncated), "--html", str(tmp_path / "a.html")]) == 2
    assert "truncated" in _one_line_error(capsys.readouterr().err)
    assert main(["view", str(tmp_path / "missing.npz"), "--html", str(tmp_path / "a.html")]) == 2
    assert "no such file" in _one_line_error(capsys.readouterr().err)
    assert main(["view", str(npz), "--html", str(tmp_path)]) == 2  # --html a directory
    assert "--html" in _one_line_error(capsys.readouterr().err)
    assert main(["view", str(npz), "--html", str(tmp_path / "ok.html")]) == 0
    assert (tmp_path / "ok.html").stat().st_size > 0


def test_bad_sidecar_through_the_cli(tmp_path, capsys):
    """A sidecar with passive = 5 used to give a traceback."""
    (tmp_path / "arm.urdf").write_text((uos.model.urdf_dir() / "arai2dof.urdf").read_text())
    (tmp_path / "arm.toml").write_text("passive = 5\n")
    assert main(["info", str(tmp_path / "arm.urdf")]) == 2
    assert "passive = 5" in _one_line_error(capsys.readouterr().err)


def test_a_failed_run_is_exit_1(tmp_path, capsys):
    """A scheduler that does not answer is a run failure (exit 1), on one line."""
    assert main(["robustness", "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1", "--n", "1",
                 "--out", str(tmp_path)]) == 1
    assert "no Dask scheduler answers" in _one_line_error(capsys.readouterr().err)


def test_huge_duration_is_one_line(tmp_path):
    r = _uos("simulate", "--duration", "1e9", "--out", str(tmp_path), "--q0", "-0.84", "1.68", "--active", "x")
    assert r.returncode in (1, 2)
    _one_line_error(r.stderr)


def test_broken_pipe_is_silent():
    """``uos info arai2dof | head -1``: the reader goes away; no traceback, no 'Exception ignored' line."""
    read, write = os.pipe()
    os.close(read)
    try:
        r = _uos("info", "arai2dof", stdout=write)
    finally:
        os.close(write)
    assert r.returncode == 141 and r.stderr == ""


def test_debug_shows_the_traceback():
    r = _uos("--debug", "info", "no_such_robot")
    assert r.returncode != 0 and "Traceback" in r.stderr and "RobotNotFound" in r.stderr
    r = _uos("info", "no_such_robot")
    assert r.returncode == 2
    _one_line_error(r.stderr)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(passive=st.lists(st.text(min_size=1, max_size=12).filter(lambda s: not s.startswith("-")), min_size=1,
                        max_size=3),
       payload=st.sampled_from(["nan", "-1", "1e308", "inf", "0.5"]))
def test_random_bad_robot_arguments(capsys, passive, payload):
    """Random passive joint names and payloads: a typed one-line error (exit 2), or a run (exit 0); never an
    exception out of main."""
    code = main(["info", "arai2dof", "--passive", *passive, "--payload-kg", payload])
    err = capsys.readouterr().err
    valid = set(passive) <= {"joint1", "joint2"} and set(passive) != {"joint1", "joint2"} and payload == "0.5"
    assert code == (0 if valid else 2)
    if code:
        _one_line_error(err)
