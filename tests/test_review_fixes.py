"""Fixes from the review of the breakaway compensation, the CLI's physics options, the wrench disturbance,
start_run, check_reach and the sensitivity report: each test failed before its fix.
"""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.studies.paper.budget import match_sentence
from underactuated_os.studies.paper.hardware_like import FIRST_ASSUMPTIONS

PAPER_6A_M = 0.14e-3


def _entry(paper_m: float, all_m: float, encoders_m: float, friction_m: float) -> dict:
    return {"paper_m": paper_m, "all": {"measured_m": all_m, "true_m": all_m},
            "budget": {"encoders": {"measured_m": encoders_m}, "friction": {"measured_m": friction_m}}}


def test_match_sentence_proposes_no_change_that_moves_the_all_effects_error_away():
    """The first assumption set's fig6a numbers: all effects 0.0308 mm below the paper's 0.14 mm, encoders alone
    0.219 mm above it. Scaling the encoder so that encoders alone gives 0.14 mm means a finer one, which lowers the
    all-effects error further: no proportional guess applies (the sentence used to propose 6.26e+03 counts/rev)."""
    s = match_sentence("fig6a", _entry(PAPER_6A_M, 0.0308e-3, 0.219e-3, 0.00993e-3), FIRST_ASSUMPTIONS)
    assert "counts/rev" not in s and "would need" not in s
    assert "no proportional guess applies" in s
    assert "0.0308 mm against the paper's 0.14 mm (x 0.22)" in s and "encoders (0.219 mm alone)" in s
    assert "all effects together are below it" in s
    # the mirror case: all effects above the paper's, the effect alone below it (a coarser encoder raises both)
    s = match_sentence("fig6a", _entry(PAPER_6A_M, 0.3e-3, 0.1e-3, 0.01e-3), FIRST_ASSUMPTIONS)
    assert "no proportional guess applies" in s and "at or below the paper's" in s and "together are above" in s


@pytest.mark.parametrize(("all_m", "alone_m", "counts"), [(0.225e-3, 0.328e-3, 4000 * 0.328 / 0.08),
                                                          (0.05e-3, 0.04e-3, 4000 * 0.04 / 0.08)])
def test_match_sentence_keeps_the_guess_when_it_moves_toward_the_paper(all_m, alone_m, counts):
    """Both on the same side of the paper's 0.08 mm (fig6b above it; a case below it): the guess stays, counts /
    (paper / alone), a finer encoder when above, a coarser one when below."""
    s = match_sentence("fig6b", _entry(0.08e-3, all_m, alone_m, 0.001e-3), FIRST_ASSUMPTIONS)
    assert f"joint 2's encoder would need about {counts:.3g} counts/rev" in s
    assert "no proportional guess" not in s


def test_breakaway_state_keeps_what_its_step_returned():
    """``BreakawayState.last_N_m`` is what :meth:`step` returned; ``FrictionCompensation.breakaway_torque``
    subtracted the smooth part in place, so it held the difference (the array was shared)."""
    robot = uos.load_robot("arai2dof", friction={"joint1": 1.0, "joint2": 0.01},
                           static_friction={"joint1": 1.3, "joint2": 0.012})
    comp = uos.FrictionCompensation(robot, breakaway=True)
    v = np.array([0.005, 0.0])  # joint1 sliding slowly, the law driving it on: the whole Coulomb level
    extra = comp.breakaway_torque(v, np.array([1.0, 0.0]))
    smooth = 1.0 * np.tanh(0.005 / robot.dry_friction.smoothing_rad_s[0])
    assert comp.breakaway.last_N_m[0] == pytest.approx(1.0, rel=1e-15)
    assert extra[0] == pytest.approx(1.0 - smooth, rel=1e-12)
    assert comp.last_breakaway_N_m is extra and comp.breakaway.last_N_m is not extra


def test_the_sensitivity_figure_band_is_no_entrys_colour():
    """The factor-3 band was tab:green, the colour of the third entry's line (payload6a): now a grey."""
    from matplotlib.colors import to_rgb
    from matplotlib.patches import Polygon, Rectangle

    from underactuated_os.studies.paper.sensitivity_figure import sensitivity_figure

    sw = {"label": "joint 2's encoder", "unit": "counts/rev", "scale": 1.0, "nominal": 4000, "values": [1000, 16384],
          "measured_m": [0.9e-3, 0.05e-3], "spread_m": [[0.5e-3, 1e-3], [0.01e-3, 0.1e-3]], "seeds": 1}
    keys = ("fig6a", "fig6b", "payload6a", "payload6b")
    sens = {"factor": 3.0, "experiments": {k: {"paper_m": 0.14e-3, "sweeps": {"j2": sw}} for k in keys}}
    fig = sensitivity_figure(sens)
    ax = fig.axes[0]
    lines = {to_rgb(line.get_color()) for line in ax.get_lines() if line.get_label() in keys}
    assert len(lines) == len(keys)
    bands = [p for p in ax.patches + ax.collections if isinstance(p, Polygon | Rectangle)
             and "within" in str(p.get_label())]
    assert len(bands) == 1
    assert to_rgb(bands[0].get_facecolor()) not in lines


@pytest.mark.parametrize(("extra", "said"), [([], "arai2dof has no dry friction, so the controller compensates none"),
                                            (["--friction", "joint1=0.05"], "compensates the arm's dry friction")])
def test_uos_simulate_says_when_the_asked_compensation_has_nothing_to_compensate(tmp_path, capsys, extra, said):
    """``--friction-compensation breakaway`` on an arm without dry friction ran without it and said nothing."""
    from underactuated_os.cli.main import main

    argv = ["simulate", "arai2dof", "--active", "y", "--q0", "-0.84", "1.68", "--duration", "0.05",
            "--friction-compensation", "breakaway", "--out", str(tmp_path), "--quiet", *extra]
    assert main(argv) == 0
    assert said in capsys.readouterr().out


def test_reproduce_help_names_the_hardware_like_key(capsys):
    """``uos reproduce --only fig6a`` writes no hardware section; the key that does (hardware_like) was nowhere in
    the help."""
    from underactuated_os.cli.main import main

    with pytest.raises(SystemExit):
        main(["reproduce", "--help"])
    assert "--only fig6a hardware_like" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("kw", [{"smoothing_rad_s": 0.1}, {"dead_band_rad_s": 0.004}])
def test_breakaway_braking_keeps_the_compensations_own_smooth_form(kw):
    """A moving active joint that the law brakes keeps the smooth form already in the law's b (nothing added): with
    a smoothing or a dead band other than the friction model's, the breakaway used the model's tanh(v / 0.01) and
    added the difference."""
    robot = uos.load_robot("arai2dof", friction={"joint1": 1.0, "joint2": 0.01},
                           static_friction={"joint1": 1.3, "joint2": 0.012})
    comp = uos.FrictionCompensation(robot, breakaway=True, **kw)
    v = np.array([0.006, 0.0])
    extra = comp.breakaway_torque(v, np.array([-1.0, 0.0]))  # the law decelerates joint1
    assert extra[0] == 0.0 and extra[1] == 0.0
    assert comp.breakaway.last_N_m[0] == pytest.approx(comp.torque(v)[0], rel=1e-15)
    driven = comp.breakaway_torque(v, np.array([1.0, 0.0]))  # driven on: the whole Coulomb level in all
    assert driven[0] + comp.torque(v)[0] == pytest.approx(1.0, rel=1e-15)


@pytest.mark.parametrize(("argv", "field"), [(["--friction", "-1"], "--friction = -1.0"),
                                             (["--static-friction", "joint1=-0.5"], "--static-friction joint1 = -0.5")])
def test_a_negative_friction_on_the_command_line_names_the_option(argv, field, capsys):
    """``--friction -1`` was refused by load_robot as ``friction = -1.0`` (its keyword, not the option typed)."""
    from underactuated_os.cli.main import main

    assert main(["info", "arai2dof", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith(f"uos: error: {field} is invalid") and ">= 0" in err


def test_a_failed_command_removes_only_its_own_directories(tmp_path, capsys):
    """In one process (a notebook, a test), a command that fails removed the empty directories an earlier, successful
    command had created too (the list of created directories was never cleared)."""
    from underactuated_os.cli.common import output_dir
    from underactuated_os.cli.main import main

    earlier = output_dir(tmp_path / "earlier")  # an earlier command's output directory, still empty
    assert main(["simulate", "arai2dof", "--out", str(tmp_path / "mine"), "--friction", "x"]) == 2
    assert earlier.is_dir() and not (tmp_path / "mine").exists()
