"""A 3-link horizontal arm with a passive third joint: both tip coordinates x and y are active."""

import argparse
from pathlib import Path

import numpy as np

import underactuated_os as uos
from underactuated_os.viz.plots import plot_response


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("results") / "examples", help="output directory")
    args = parser.parse_args()

    robot = uos.load_robot("planar3")  # joint3 passive
    coords = uos.Cartesian(robot, axes="xy")
    q0 = np.array([-0.4, 1.8, 0.7])  # [rad]
    x0 = coords.value(q0)
    ctrl = uos.OperationalSpaceController(robot, coords, ["x", "y"], uos.PIDGains.triple_pole(10.0))
    target = x0 + [0.02, -0.03]  # [m]
    log = uos.simulate(robot, ctrl, q0, None, 3.0, reference=uos.MinimumJerk(x0, target, 1.0))
    print(f"final tip error: {np.abs(log.error[-1]).max():.2e} m")
    print("wrote", plot_response(log, args.out / "planar3_step.png", title="planar3: minimum-jerk move"))


if __name__ == "__main__":
    main()
