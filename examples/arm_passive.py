"""An example-robot-data arm with one passive joint: the tip moves 1 cm along x, the passive joint follows.

The arm, its passive joint and a well-conditioned start posture come from the table of arm scenarios
(``underactuated_os.studies.arms.ARM_SCENARIOS``: ur5, panda, kinova, z1, so101); the rest is written out here.
"""

import argparse
from pathlib import Path

import numpy as np

import underactuated_os as uos
from underactuated_os.studies.arms import ARM_SCENARIOS, arm_coordinates
from underactuated_os.viz import plot_response

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--arm", choices=sorted(ARM_SCENARIOS), default="ur5", help="which arm (default ur5)")
parser.add_argument("--out", type=Path, default=Path("results") / "examples", help="output directory")
parser.add_argument("--pole", type=float, default=10.0, help="triple pole of the PID loop [rad/s]")
args = parser.parse_args()
scenario = ARM_SCENARIOS[args.arm]

# The arm with its passive joint (a holding brake and an encoder, no motor).
robot = uos.load_robot(scenario.robot, passive=list(scenario.passive))
print(robot.summary())

# As many active components as motors: the tip position, then its orientation or the last active joints' angles.
coords = arm_coordinates(robot)
active = list(coords.names[: robot.n_active])
ctrl = uos.OperationalSpaceController(robot, coords, active, uos.PIDGains.triple_pole(args.pole))

# Move the first active component (the tip's x) by 1 cm along a minimum-jerk reference, then hold.
q0 = robot.configuration(np.array(scenario.q0))
x0 = coords.value(q0)[ctrl.active_rows]
goal = x0 + np.eye(len(x0))[0] * scenario.step_m
log = uos.simulate(robot, ctrl, q0, None, scenario.duration_s, reference=uos.MinimumJerk(x0, goal, scenario.move_s))

print(f"active components {active}; passive joint {list(robot.passive_joints)}")
print(f"final tip error {np.abs(log.error[-1, :3]).max() * 1e3:.2e} mm, peak torque {np.abs(log.tau).max():.1f} N m, "
      f"smallest singularity measure {np.nanmin(log.measure):.3f}")
png = plot_response(log, args.out / f"{args.arm}_passive.png", title=f"{args.arm}: passive {scenario.passive[0]}")
print("wrote", png)
