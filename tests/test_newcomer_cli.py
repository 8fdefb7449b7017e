"""The user's first hour: the README's and docs/usage.md's Python blocks run as written, `uos simulate` on a URDF of
one's own (a 4-link chain with one passive joint), and hostile input, each a one-line typed message with exit 2 (bad
input) or 1 (a failed run), no traceback and no file or directory left behind.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import underactuated_os as uos
from underactuated_os.cli.main import main
from underactuated_os.studies.tip_move import check_reach

ROOT = Path(__file__).resolve().parents[1]


def _one_line_error(err: str) -> str:
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("uos: error: "), err
    return lines[0]


def _python_blocks(doc: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / doc).read_text(), re.S)


# ------------------------------------------------------------------ the docs' Python, as written
def test_usage_singularity_policy_block_runs_as_written(tmp_path, monkeypatch):
    """The block of "Singularity policies and events" stands alone (after the first block's imports) and its run
    meets the crossing it says, with the brake policy."""
    monkeypatch.chdir(tmp_path)
    blocks = _python_blocks("docs/usage.md")
    block = next(b for b in blocks if 'policy="brake"' in b)
    scope: dict = {}
    exec(compile("import numpy as np\nimport underactuated_os as uos\n" + block, "usage.md", "exec"), scope)
    ev = scope["log"].events_of("singularity")
    assert ev and ev[0]["policy"] == "brake" and ev[0]["t"] == pytest.approx(0.412, abs=0.01)


@pytest.mark.parametrize("doc", ["README.md", pytest.param("docs/usage.md", marks=pytest.mark.slow)])  # ~8 s
def test_every_python_block_runs_in_order(tmp_path, monkeypatch, doc):
    """Each document's blocks, one after the other in one namespace as a reader runs them (the live meshcat
    ``play`` left out: it serves a viewer)."""
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    for i, block in enumerate(_python_blocks(doc)):
        code = "\n".join(ln for ln in block.splitlines() if not ln.startswith("play("))
        exec(compile(code, f"{doc} block {i}", "exec"), scope)
    if doc == "README.md":
        assert {p.name for p in (tmp_path / "results").iterdir()} >= {"step.png", "step.npz", "step.csv",
                                                                       "step.html"}


# ------------------------------------------------------------------ a URDF of one's own
def _chain_urdf(masses=(0.986, 0.726, 1.476, 0.609), ixx3: str | None = None) -> str:
    axes, lengths = ["0 0 1", "0 1 0", "0 1 0", "1 0 0"], [0.25, 0.3, 0.2, 0.15]
    links, joints, parent, offset = [], [], "base_link", 0.1
    for i, (m, length) in enumerate(zip(masses, lengths, strict=True)):
        izz = m * length**2 / 12
        ixx = ixx3 if i == 2 and ixx3 is not None else f"{izz / 20:.6g}"
        links.append(f'<link name="link{i + 1}"><inertial><origin xyz="{length / 2} 0 0"/><mass value="{m}"/>'
                     f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{izz:.6g}" iyz="0" izz="{izz:.6g}"/></inertial>'
                     '</link>')
        joints.append(f'<joint name="j{i + 1}" type="revolute"><parent link="{parent}"/><child link="link{i + 1}"/>'
                      f'<origin xyz="{offset} 0 0"/><axis xyz="{axes[i]}"/><limit lower="-3" upper="3" effort="100" '
                      'velocity="10"/><dynamics damping="0.05"/></joint>')
        parent, offset = f"link{i + 1}", length
    return ('<?xml version="1.0"?><robot name="chain4"><link name="base_link"/>' + "".join(links) + "".join(joints)
            + '<link name="tool"/><joint name="tool_joint" type="fixed"><parent link="link4"/><child link="tool"/>'
              '<origin xyz="0.15 0 0"/></joint></robot>')


@pytest.fixture()
def chain4(tmp_path) -> Path:
    path = tmp_path / "chain4.urdf"
    path.write_text(_chain_urdf())
    return path


def test_simulate_a_urdf_of_ones_own(tmp_path, chain4, capsys):
    """The advisor's move on a 4-link chain with j3 passive: written, converged, and the passive row of the
    dynamics holds along the logged motion (Pinocchio's RNEA with central differences: zero torque on j3)."""
    out = tmp_path / "out"
    assert main(["simulate", str(chain4), "--passive", "j3", "--duration", "0.5", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "chain4 on pinocchio: passive ['j3']" in text
    assert {p.name for p in out.iterdir()} == {"simulate.npz", "simulate.csv", "simulate.png"}
    log = uos.SimulationLog.load(out / "simulate.npz")
    robot = uos.load_robot(chain4, passive=["j3"])
    assert np.abs(log.error[-1]).max() < 1e-3
    dt = log.t[1] - log.t[0]
    data = robot.model.createData()
    p = robot.passive_idx[0]
    worst, scale = 0.0, 0.0
    for k in range(1, len(log.t) - 1, 7):
        a = (log.v[k + 1] - log.v[k - 1]) / (2 * dt)
        tau = pin.rnea(robot.model, data, log.q[k], log.v[k], a) + robot.damping * log.v[k]
        worst, scale = max(worst, abs(tau[p])), max(scale, np.abs(tau).max())
    assert worst < 1e-3 * scale


# ------------------------------------------------------------------ hostile input
@pytest.mark.parametrize("make_args, code, match", [
    (lambda d: ["simulate", str(d / "missing.urdf")], 2, "no such file"),
    (lambda d: ["simulate", str(d / "negmass.urdf"), "--passive", "j3"], 2, "mass -1.0 kg is not a positive"),
    (lambda d: ["simulate", str(d / "naninertia.urdf"), "--passive", "j3"], 2, "ixx='nan'"),
    (lambda d: ["simulate", str(d / "chain4.urdf"), "--passive", "j9"], 2, "Unknown joint 'j9'"),
    (lambda d: ["simulate", str(d / "chain4.urdf"), "--passive", "j3", "--step", "5"], 2, "out of reach"),
    (lambda d: ["simulate", "arai2dof", "--active", "x", "--step", "1"], 2, "beyond the reach of arai2dof"),
    (lambda d: ["simulate", "arai2dof", "--duration", "0.0031"], 2, "whole number of control periods"),
    (lambda d: ["simulate", "arai2dof", "--q0", "nan", "1"], 2, "finite"),
    (lambda d: ["simulate", "arai2dof", "--payload-kg", "-1"], 2, "Payload.mass"),
    (lambda d: ["simulate", "planar3", "--active", "x", "y", "--step", "-0.3", "--duration", "0.2"], 1,
     "Dynamic singularity"),
    (lambda d: ["reproduce", "--only", "nothing"], 2, "--only = 'nothing' is invalid"),
])
def test_hostile_input_is_one_typed_line_and_leaves_nothing(tmp_path, capsys, make_args, code, match):
    (tmp_path / "chain4.urdf").write_text(_chain_urdf())
    (tmp_path / "negmass.urdf").write_text(_chain_urdf(masses=(0.986, -1.0, 1.476, 0.609)))
    (tmp_path / "naninertia.urdf").write_text(_chain_urdf(ixx3="nan"))
    out = tmp_path / "new" / "out"  # created by the command, and removed again when it fails
    assert main([*make_args(tmp_path), "--out", str(out)]) == code
    assert match in _one_line_error(capsys.readouterr().err)
    assert not (tmp_path / "new").exists()


def test_a_failed_run_leaves_an_existing_out_directory_alone(tmp_path, capsys):
    (tmp_path / "keep.txt").write_text("mine")
    assert main(["simulate", "no_such_robot", "--out", str(tmp_path)]) == 2
    capsys.readouterr()
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


@pytest.mark.parametrize("argv, match", [
    (["simulate", "--duration", "-1"], "argument --duration: must be a positive number, got -1"),
    (["simulate", "arai2dof", "--dt", "0"], "unrecognized arguments: --dt 0"),
    (["simulate", "--substeps", "0"], "argument --substeps"),
    (["virtual-arm", "--port", "99999"], "must be a UDP port in 0..65535"),
    (["loop", "--port", "-2"], "must be a UDP port"),
    ([], "the following arguments are required: COMMAND"),
])
def test_usage_errors_are_one_line(capsys, argv, match):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    line = _one_line_error(capsys.readouterr().err)
    assert match in line and "--help" in line


@pytest.mark.parametrize("out", ["/proc/uos_newcomer", "FILE"])
def test_unusable_out_folder(tmp_path, capsys, out):
    (tmp_path / "FILE").write_text("x")
    target = str(tmp_path / "FILE") if out == "FILE" else out
    assert main(["simulate", "arai2dof", "--out", target]) == 2
    assert "--out" in _one_line_error(capsys.readouterr().err)


def test_the_installed_command_exits_2_without_a_traceback(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, "-m", "underactuated_os", "simulate", "arai2dof", "--duration", "-1"],
                       cwd=tmp_path, capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 2
    _one_line_error(r.stderr)
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ the reach check and the old plot options
def test_check_reach_against_the_closed_form(arai):
    """arai2dof's reach is L1 + L2 = 0.6 m: a target 0.6 m from the base is reachable, 0.6 m + 1 um is not."""
    assert arai.reach() == pytest.approx(0.6, abs=1e-12)
    q = arai.configuration(np.array([0.0, 0.0]))  # stretched along x: the tip at (0.6, 0, 0)
    bent = arai.configuration(np.array([0.0, np.pi / 2]))  # the tip at (0.3, 0.3, 0)
    check_reach(arai, "x", bent, 0.3 * (np.sqrt(3.0) - 1.0) - 1e-9)  # to (0.3 sqrt(3), 0.3): 0.6 m from the base
    with pytest.raises(uos.InvalidArgument, match="beyond the reach"):
        check_reach(arai, "x", bent, 0.3 * (np.sqrt(3.0) - 1.0) + 1e-6)
    with pytest.raises(uos.InvalidArgument, match="beyond the reach"):
        check_reach(arai, "x", q, 1e-6)
    check_reach(arai, "x", q, -1.2)  # back through the base to (-0.6, 0, 0)
    check_reach(arai, "joint1", q, 50.0)  # a joint's step is an angle: not checked
    check_reach(arai, None, None, 1.2)
    with pytest.raises(uos.InvalidArgument, match="at most 2 x its reach"):
        check_reach(arai, None, None, 1.2 + 1e-6)


@pytest.mark.parametrize("kwargs, match", [({"unit_scale": 1e3}, "unit_scale"),
                                           ({"xy": ("x", "z")}, r"plane=\(0, 2\)")])
def test_plot_response_names_the_replacement_of_its_old_options(tmp_path, kwargs, match):
    from underactuated_os.viz import plot_response

    robot = uos.load_robot("arai2dof")
    ctrl = uos.OperationalSpaceController(robot, uos.Cartesian(robot), ["y"])
    q0 = robot.configuration(np.array([-0.84, 1.68]))
    log = uos.simulate(robot, ctrl, q0, None, 0.02, reference=uos.Step([0.05]))
    with pytest.raises(uos.InvalidArgument, match=match):
        plot_response(log, tmp_path / "a.png", **kwargs)
    assert not (tmp_path / "a.png").exists()
    assert plot_response(log, tmp_path / "b.png", plane=(0, 2)).exists()
