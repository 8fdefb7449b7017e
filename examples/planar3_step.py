"""A 3-link horizontal arm with a passive third joint: both tip coordinates x and y are active (two motors).

Run: python examples/planar3_step.py [--out DIR]   (writes DIR/planar3_step.png and .html)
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

robot = uos.load_robot("planar3")  # joints 1 and 2 with motors, joint 3 passive
coords = uos.Cartesian(robot, axes="xy")  # two motors: both tip coordinates are active
ctrl = uos.OperationalSpaceController(robot, coords, ["x", "y"], uos.PIDGains.triple_pole(10.0))

# From rest at this posture, the tip moves 2 cm along x and -3 cm along y in 1 s (minimum jerk), then holds.
q0 = np.array([-0.4, 1.8, 0.7])  # [rad]
x0 = coords.value(q0)
target = x0 + np.array([0.02, -0.03])  # [m]
log = uos.simulate(robot, ctrl, q0, None, 3.0, reference=uos.MinimumJerk(x0, target, 1.0))

print(f"tip error at the end: {np.abs(log.error[-1]).max() * 1e3:.2e} mm")
print(f"the passive joint3 turned by {np.ptp(log.q[:, 2]):.3f} rad; peak torque {np.abs(log.tau).max():.2f} N m")
print("wrote", plot_response(log, out / "planar3_step.png", title="planar3: minimum-jerk move of x and y"))
print("wrote", record_html(robot, log, out / "planar3_step.html"))
