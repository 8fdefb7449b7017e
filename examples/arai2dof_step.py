"""Fig. 6(a) of the paper: the 2-link arm's tip steps 5 cm in y (the active component); x (passive) follows.

Run: python examples/arai2dof_step.py [--out DIR]   (writes DIR/arai2dof_step.png, .npz, .csv, .html)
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

# The arm of Table I: two 0.3 m links in a horizontal plane, joint 1 with a motor, joint 2 passive (a brake only).
robot = uos.load_robot("arai2dof")

# Operational coordinates: the tip's x and y [m]. One motor, so one active component: y.
coords = uos.Cartesian(robot, axes="xy")
gains = uos.PIDGains.triple_pole(10.0)  # Kp = 300, Kv = 30, Ki = 1000: three closed-loop poles at -10 rad/s
ctrl = uos.OperationalSpaceController(robot, coords, active=["y"], gains=gains)

# Start at rest with the tip at (0.4, 0) m, elbow up; the reference of y steps to 0.05 m at t = 0.
q0 = uos.inverse_kinematics(coords, [0.4, 0.0], np.array([-0.8, 1.7]))
log = uos.simulate(robot, ctrl, q0, None, duration=3.0, reference=uos.Step([0.05]))

# What happened, in mm and N m.
x, y = log.component("x"), log.component("y")
print(f"y: {round(y[0] * 1e3, 1) + 0.0:.1f} mm -> {y[-1] * 1e3:.4f} mm (reference 50 mm); "
      f"steady error {abs(y[-1] - 0.05) * 1e3:.2e} mm")
print(f"x (passive component) moved from {x[0] * 1e3:.1f} mm to {x[-1] * 1e3:.1f} mm by dynamic coupling")
print(f"peak torque {np.abs(log.tau).max():.1f} N m; smallest coupling measure {np.nanmin(log.measure):.3f}")

# The plot, the log and a 3-D playback (open the .html in a browser; it loops).
print("wrote", plot_response(log, out / "arai2dof_step.png", title="arai2dof: y steps 50 mm"))
log.save(out / "arai2dof_step")
print("wrote", record_html(robot, log, out / "arai2dof_step.html"))
