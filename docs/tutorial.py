# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Tutorial: your own arm with a passive joint, from URDF to playback
#
# This notebook is kept as a script (`docs/tutorial.py`, jupytext's percent format): open it in Jupyter with
# jupytext installed, or turn it into a notebook with `jupytext --to ipynb docs/tutorial.py`. It runs in CI
# (`tests/test_docs.py`, with nbmake) in well under 30 s.
#
# What it does, step by step:
#
# 1. writes **your URDF**: a three-link horizontal arm (any fixed-base URDF arm works the same way);
# 2. loads it and says which joint is **passive** (a holding brake and an encoder, no motor);
# 3. chooses the **active components**, the operational coordinates the motors control, with the advisor
#    (`uos.advise`), and shows how to choose them by hand;
# 4. simulates a move of the tip;
# 5. plots it, saves its log, and writes a **3-D playback** that opens in any browser.
#
# The words in bold are explained in the [glossary](glossary.md).

# %%
from pathlib import Path

import numpy as np

import underactuated_os as uos
from underactuated_os.viz import plot_response, record_html

out = Path("tutorial_out")  # everything this notebook writes goes here
out.mkdir(exist_ok=True)

# %% [markdown]
# ## 1. Your URDF
#
# Three links of 0.25 m turning about vertical axes (so gravity does not act on the joints), each with its mass,
# centre of mass and inertia, and a cylinder to draw it. In your own work this is the file of your arm.

# %%
def link(name: str, mass_kg: float, length_m: float, rgba: str) -> str:
    """A slender rod along x: its inertial and its visual."""
    i_zz = mass_kg * length_m**2 / 12
    return f"""
  <link name="{name}">
    <inertial>
      <origin xyz="{length_m / 2} 0 0"/>
      <mass value="{mass_kg}"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="{i_zz}" iyz="0" izz="{i_zz}"/>
    </inertial>
    <visual>
      <origin xyz="{length_m / 2} 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.015" length="{length_m}"/></geometry>
      <material name="{name}_colour"><color rgba="{rgba}"/></material>
    </visual>
  </link>"""


def joint(name: str, parent: str, child: str, x_m: float) -> str:
    """A revolute joint about z at x_m along its parent."""
    return f"""
  <joint name="{name}" type="revolute">
    <parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{x_m} 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="50" velocity="10"/>
    <dynamics damping="0.05"/>
  </joint>"""


urdf = f"""<?xml version="1.0"?>
<robot name="my_arm">
  <link name="world"/>
  {link("link1", 1.5, 0.25, "0.6 0.6 0.65 1")}{link("link2", 1.0, 0.25, "0.6 0.6 0.65 1")}
  {link("link3", 0.5, 0.25, "0.6 0.6 0.65 1")}
  <link name="tip"/>
  {joint("shoulder", "world", "link1", 0.0)}{joint("elbow", "link1", "link2", 0.25)}
  {joint("wrist", "link2", "link3", 0.25)}
  <joint name="tip_joint" type="fixed"><parent link="link3"/><child link="tip"/><origin xyz="0.25 0 0"/></joint>
</robot>
"""
urdf_path = out / "my_arm.urdf"
urdf_path.write_text(urdf)

# %% [markdown]
# ## 2. Load it and say which joint is passive
#
# Here the elbow has no motor: `passive=["elbow"]`. The motors get a rotor inertia (`armature`, [kg m²]); the
# URDF's `<dynamics damping>` is the viscous friction [N m s/rad]. The model is checked on loading (positive
# masses, physical inertias, a serial chain with a tip), and a bad file is refused with a message that names the
# field and the fix.

# %%
robot = uos.load_robot(urdf_path, passive=["elbow"], armature={"shoulder": 0.01, "wrist": 0.01}, tip="tip")
print(robot.summary())

# %% [markdown]
# ## 3. Choose the active components
#
# With two motors, two **active components** can follow a reference; the third coordinate of the tip, and the
# passive elbow, move by the arm's own **dynamic coupling**. Not every choice works everywhere: where the passive
# rows of the dynamics cannot be met (the **dynamic singularity**), the control law has no solution. The advisor
# ranks the candidate sets (tip axes, polar coordinates, joint angles) and finds, for each, a posture whose
# neighbourhood stays regular (a **coupling measure** well above 0).

# %%
advice = uos.advise(robot, axes="xy", n_starts=40, improve=2)
print(advice.table(top=5))
choice = advice.best
print("advisor's choice:", choice.components, "at q0 =", np.round(choice.angles, 3), "[rad]")

# %% [markdown]
# The choice comes with its coordinates (`choice.coords`, exactly the active components) and posture (`choice.q`).
# You can also build the coordinates yourself: `Cartesian` (the tip's x, y, z), `Polar`, `JointCoordinates`
# (joint angles), and `Stack` to put several together. The controller takes the coordinates and the names of the
# active ones; `coords.names` lists every component and `ctrl.active_rows` says which rows are active.

# %%
by_hand = uos.Stack(uos.Cartesian(robot, axes="xy"), uos.JointCoordinates(robot, ["wrist"]))
print("components:", by_hand.names)
ctrl_by_hand = uos.OperationalSpaceController(robot, by_hand, ["x", "wrist"], uos.PIDGains.triple_pole(10.0))
print("active rows:", ctrl_by_hand.active_rows)

# %% [markdown]
# ## 4. A simulated move
#
# The advisor's components move 2 cm (or 0.02 rad) along a minimum-jerk reference in 0.6 s, then hold. The PID
# gains put a triple pole at -10 rad/s. `simulate` runs the closed loop with a 2 ms control period (zero-order
# hold) and RK4 on the full dynamics, and returns a log of every period.

# %%
coords = choice.coords
ctrl = uos.OperationalSpaceController(robot, coords, list(choice.components), uos.PIDGains.triple_pole(10.0))
q0 = choice.q
x0 = coords.value(q0)[ctrl.active_rows]
goal = x0 + 0.02
log = uos.simulate(robot, ctrl, q0, None, duration=1.5, reference=uos.MinimumJerk(x0, goal, 0.6))

final = coords.value(log.q[-1])[ctrl.active_rows]
for name, reached, wanted in zip(choice.components, final, goal, strict=True):
    unit, scale = ("mm", 1e3) if name in ("x", "y", "z", "r") else ("rad", 1.0)
    print(f"{name}: {reached * scale:.3f} {unit} (target {wanted * scale:.3f} {unit})")
print(f"peak torque {np.abs(log.tau).max():.2f} N m; smallest coupling measure {np.nanmin(log.measure):.3f}")
print("passive elbow moved by", f"{np.ptp(log.q[:, robot.model.joints[robot.model.getJointId('elbow')].idx_q]):.3f}",
      "rad")

# %% [markdown]
# Everything that happened during the run (brakes, policy decisions at a singularity, limits) is in `log.events`;
# `uos.simulation.event_lines(log)` tells it one line per event (none here: the run stayed regular).

# %%
print(uos.simulation.event_lines(log) or "no events")

# %% [markdown]
# ## 5. Plots, the log, and a 3-D playback
#
# `plot_response` draws the active components against their reference, the error, the tip's path and the torques.
# `log.save` writes the log as `.npz` (read back with `uos.SimulationLog.load`) and `.csv`. `record_html` writes a
# self-contained page: open it in a browser (no network needed); it plays in a loop, with meshcat's controls open
# on "Animations" (pause, play, reset, the time slider, the speed). From a terminal, `uos view LOG.npz` plays a
# saved log live, `uos view LOG.npz --html OUT.html` writes the same page.

# %%
png = plot_response(log, out / "my_arm_move.png", title="my_arm: elbow passive")
log.save(out / "my_arm_move")
page = record_html(robot, log, out / "my_arm_move.html")
print("wrote", png, "and", page)
assert uos.SimulationLog.load(out / "my_arm_move.npz").q.shape == log.q.shape

# %%
from IPython.display import Image  # noqa: E402

Image(filename=str(png), width=700)

# %% [markdown]
# ## Where next
#
# - [Usage](usage.md): brakes, sensors, singularity policies (`policy="brake"` or `"switch"`), paths and
#   point-to-point moves, other engines (MuJoCo, compiled).
# - `examples/`: scripts to copy, one scenario each.
# - [API reference](api/index.md): every public function and class.
