"""A 3-link arm with two passive joints and one motor keeps its tip on a straight line (Sec. IV-D).

With the brakes on, the motor accelerates the arm to the path's start at the initial speed; the brakes are released
there, and from then on the one motor holds the tip's deviation from the line at zero while the tip coasts along it
(its speed follows eq. (24)); the run stops at the end of the line (lambda > 1). No auxiliary coordinates are needed.

Run: python examples/planar3_two_passive_path.py [--speed M_S] [--out DIR]
"""

import argparse
from pathlib import Path

import numpy as np

import underactuated_os as uos
from underactuated_os.viz import plot_path_run, record_html

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--speed", type=float, default=0.5, help="initial speed along the path [m/s]")
parser.add_argument("--out", type=Path, default=Path("results") / "examples", help="output directory")
args = parser.parse_args()
args.out.mkdir(parents=True, exist_ok=True)

robot = uos.load_robot("planar3", passive=["joint2", "joint3"])  # joint1 is the only motor

# The desired path: x = 0.5 m, from y = 0 to y = 0.3 m. The tracker makes the deviation d from it active.
path = uos.LinePath((0.5, 0.0), (0.5, 0.3))
tracker = uos.PathTrackingController(robot, path, gains=uos.PIDGains.triple_pole(10.0), axes="xy")

# The braked launch: 0.3 s with the brakes on, reaching the path's start at the speed asked, then release.
launch = tracker.plan_launch(args.speed, 0.3, q_guess=np.array([-0.9, 1.4, 0.4]))
log = uos.simulate(robot, tracker.supervisor(launch), launch.q_start, None, 4.0)

tracking = log.t >= 0.3 - 1e-12
deviation_mm = np.abs(log.p[tracking, :-1]).max() * 1e3  # the path coordinates are (d, s): d is the deviation
print(f"max deviation from the line after the release: {deviation_mm:.4f} mm")
for line in uos.simulation.event_lines(log, ("brake", "stop")):
    print(line)

tips = np.array([tracker.cartesian.value(q) for q in log.q])
png = plot_path_run(log, path.sample(200), args.out / "planar3_two_passive_path.png", tip_points=tips,
                    title="planar3, joints 2 and 3 passive: one motor keeps the tip on x = 0.5 m", t_release=0.3)
print("wrote", png)
print("wrote", record_html(robot, log, args.out / "planar3_two_passive_path.html", path_points=path.sample(200)))
