"""``--gravity GX GY GZ``, ``--friction`` and ``--static-friction`` on every ``uos`` subcommand that loads an arm."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from underactuated_os.cli.common import load_from_args, robot_options
from underactuated_os.cli.main import build_parser, main
from underactuated_os.realtime.process import VirtualArmProcess

ARM_COMMANDS = ["info", "simulate", "advise", "loop", "virtual-arm", "robustness"]


def _one_line_error(err: str) -> str:
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("uos: error: "), err
    return lines[0]


@pytest.mark.parametrize("command", ARM_COMMANDS)
def test_every_arm_command_takes_gravity_and_friction(command):
    args = build_parser().parse_args([command, "arai2dof", "--gravity", "0", "-9.81", "0", "--friction",
                                      "joint1=0.2", "--static-friction", "0.3"])
    assert args.gravity == ["0", "-9.81", "0"]
    assert args.friction == ["joint1=0.2"] and args.static_friction == ["0.3"]


def test_gravity_reaches_the_model_and_its_torques():
    g = np.array([0.3, -9.81, 1.2])
    args = build_parser().parse_args(["info", "arai2dof", "--gravity", *map(str, g)])
    robot = load_from_args(args)
    np.testing.assert_array_equal(robot.model.gravity.linear, g)
    # independent: Pinocchio's gravity torque on the URDF's own model with that gravity set by hand
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    model.gravity.linear = g
    q = np.array([0.7, -1.1])
    expected = pin.computeGeneralizedGravity(model, model.createData(), q)
    assert np.abs(expected).max() > 1.0  # in-plane gravity on the horizontal arm: a real torque
    np.testing.assert_allclose(robot.terms(q, np.zeros(2)).b, expected, rtol=0, atol=1e-9)


def test_info_shows_gravity_and_friction(capsys):
    assert main(["info", "arai2dof", "--gravity", "0", "0", "-1.62", "--friction", "joint1=0.25",
                 "--static-friction", "joint1=0.4"]) == 0
    out = capsys.readouterr().out
    assert "gravity: [0.000, 0.000, -1.620] m/s^2" in out
    row = next(ln for ln in out.splitlines() if ln.strip().startswith("joint1") and "0.25" in ln)
    assert row.split()[1:3] == ["0.25", "0.4"]


def test_friction_one_number_for_every_joint():
    robot = load_from_args(build_parser().parse_args(["info", "arai2dof", "--friction", "0.15"]))
    np.testing.assert_array_equal(robot.dry_friction.coulomb_N_m, [0.15, 0.15])
    np.testing.assert_array_equal(robot.dry_friction.static_N_m, [0.15, 0.15])


@pytest.mark.parametrize("extra,match", [
    (["--gravity", "0", "nan", "0"], "--gravity = '0 nan 0' is invalid: every entry must be finite"),
    (["--gravity", "0", "inf", "0"], "every entry must be finite"),
    (["--gravity", "0", "0"], "it must be 3 numbers [m/s^2], got 2"),
    (["--gravity", "0", "0", "-9.81", "1"], "got 4"),
    (["--gravity", "0", "zero", "0"], "'zero' is not a number"),
    (["--friction", "joint1=abc"], "--friction joint1 = 'abc' is invalid: it is not a number"),
    (["--friction", "joint1"], "--friction = 'joint1' is invalid: it is not a number"),
    (["--friction", "joint1=0.1", "0.2"], "'0.2' is not JOINT=VALUE"),
    (["--friction", "nan"], "it must be finite"),
    (["--friction", "-1"], "friction = -1.0 is invalid"),
    (["--friction", "nojoint=0.1"], "Unknown joint 'nojoint'"),
    (["--friction", "0.3", "--static-friction", "0.1"], "the breakaway level must be >= the Coulomb friction"),
])
@pytest.mark.parametrize("command", ["info", "simulate"])
def test_bad_values_are_one_typed_line_exit_2(tmp_path, capsys, command, extra, match):
    out = ["--out", str(tmp_path / "out")] if command == "simulate" else []
    assert main([command, "arai2dof", *out, *extra]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert match in line
    assert "Pass" in line or "Valid joints" in line or "Raise" in line  # the fix
    if command == "simulate":
        assert not any((tmp_path / "out").glob("simulate*"))  # nothing written


def test_simulate_under_in_plane_gravity(tmp_path, capsys):
    """The horizontal arm drawn in the x-y plane under gravity -y: the advisor's move converges, and its torques are
    not those of the same move without gravity in the plane (the law carries g(q)).
    """
    from underactuated_os.simulation.log import SimulationLog

    assert main(["simulate", "arai2dof", "--gravity", "0", "-9.81", "0", "--duration", "1",
                 "--out", str(tmp_path / "g")]) == 0
    log = SimulationLog.load(tmp_path / "g" / "simulate.npz")
    assert abs(log.error[-1][0]) < 1e-4
    q0 = [f"{a:.17g}" for a in log.q[0]]
    assert main(["simulate", "arai2dof", "--duration", "1", "--active", "x", "--q0", *q0,
                 "--out", str(tmp_path / "flat")]) == 0
    capsys.readouterr()
    flat = SimulationLog.load(tmp_path / "flat" / "simulate.npz")
    model = pin.buildModelFromUrdf(str(load_from_args(build_parser().parse_args(["info"])).urdf_path))
    model.gravity.linear = np.array([0.0, -9.81, 0.0])
    grav = pin.computeGeneralizedGravity(model, model.createData(), log.q[0])
    assert np.abs(grav).max() > 0.1  # gravity acts in the plane here
    assert np.abs(log.tau[:, 0] - flat.tau[:, 0]).max() > 0.05


def test_loop_passes_the_robot_options_to_its_virtual_arm():
    args = build_parser().parse_args(["loop", "arai2dof", "--gravity", "0", "-9.81", "0", "--friction", "0.1",
                                      "--tip", "tip"])
    cmd = VirtualArmProcess("arai2dof", passive=["joint2"], **robot_options(args)).command()
    i = cmd.index("--gravity")
    assert cmd[i + 1:i + 4] == ["0", "-9.81", "0"]
    assert cmd[cmd.index("--friction") + 1] == "0.1" and cmd[cmd.index("--tip") + 1] == "tip"
    # the child's parser reads what the parent wrote
    child = build_parser().parse_args(cmd[cmd.index("virtual-arm"):])
    assert load_from_args(child).model.gravity.linear[1] == -9.81


@pytest.mark.parametrize("token, value", [("-1e3", -1000.0), ("-9.81E+0", -9.81), ("-.5", -0.5), ("-2.", -2.0)])
def test_a_negative_number_in_exponent_form_is_a_number(token, value):
    args = build_parser().parse_args(["info", "arai2dof", "--gravity", "0", "0", token])
    assert args.gravity == ["0", "0", token]
    np.testing.assert_array_equal(load_from_args(args).model.gravity.linear, [0.0, 0.0, value])


def test_an_option_is_still_an_option_after_gravity():
    args = build_parser().parse_args(["info", "arai2dof", "--gravity", "0", "0", "-1", "--tip", "link2"])
    assert args.gravity == ["0", "0", "-1"] and args.tip == "link2"
