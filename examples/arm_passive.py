"""A UR5 whose last wrist joint has lost its motor: the tip moves 1 cm along x, the passive joint follows.

Five motors, so five active components: the tip's x, y, z and the angles of the last two active joints. The same
steps work for any arm (Panda, Kinova, Z1, SO-101, your URDF): change the name, the passive joint and the start
posture; `uos advise ARM --passive JOINT` proposes active components and postures that stay regular, and
`underactuated_os/studies/arms.py` lists the postures used for the bundled scenarios.

Run: python examples/arm_passive.py [--out DIR]   (writes DIR/ur5_passive.png and .html)
"""

import argparse
from pathlib import Path

import numpy as np

import underactuated_os as uos
from underactuated_os.viz import plot_response, record_html

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("results") / "examples", help="output directory")
out = parser.parse_args().out
out.mkdir(parents=True, exist_ok=True)

# The arm (from example-robot-data) with its passive joint: a holding brake and an encoder, no motor.
robot = uos.load_robot("ur5", passive=["wrist_3_joint"])
print(robot.summary())

# As many active components as motors: the tip's position, then the last two active joints' angles.
coords = uos.Stack(uos.Cartesian(robot, axes="xyz"), uos.JointCoordinates(robot, list(robot.active_joints[-2:])))
active = list(coords.names)  # ('x', 'y', 'z', 'wrist_1_joint', 'wrist_2_joint')
ctrl = uos.OperationalSpaceController(robot, coords, active, uos.PIDGains.triple_pole(10.0))

# A well-conditioned start posture [rad]; the tip's x moves 1 cm along a minimum-jerk reference in 0.5 s.
q0 = robot.configuration(np.array([0.04, 1.35, -1.07, 1.35, -0.56, -0.23]))
x0 = coords.value(q0)[ctrl.active_rows]
goal = x0 + np.array([0.01, 0.0, 0.0, 0.0, 0.0])
log = uos.simulate(robot, ctrl, q0, None, 1.5, reference=uos.MinimumJerk(x0, goal, 0.5))

wrist3 = robot.model.joints[robot.model.getJointId("wrist_3_joint")].idx_q
print(f"active components {active}; passive joint wrist_3_joint turned by {np.ptp(log.q[:, wrist3]):.4f} rad")
print(f"final tip error {np.abs(log.error[-1, :3]).max() * 1e3:.2e} mm, peak torque {np.abs(log.tau).max():.1f} N m, "
      f"smallest coupling measure {np.nanmin(log.measure):.3f}")
print("wrote", plot_response(log, out / "ur5_passive.png", title="ur5: passive wrist_3_joint"))
print("wrote", record_html(robot, log, out / "ur5_passive.html"))
