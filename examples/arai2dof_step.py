"""Step response of the paper's 2-DOF arm with y active (Fig. 6(a)), with a plot."""

import argparse
from pathlib import Path

import numpy as np

import underactuated_os as uos
from underactuated_os.viz.plots import plot_response


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("results") / "examples", help="output directory")
    parser.add_argument("--pole", type=float, default=10.0, help="triple pole [rad/s]")
    args = parser.parse_args()

    robot = uos.load_robot("arai2dof")  # joint 2 passive, Table I parameters
    coords = uos.Cartesian(robot, axes="xy")  # tip position [m]
    q0 = uos.inverse_kinematics(coords, [0.4, 0.0], np.array([-0.8, 1.7]))  # tip at (0.4, 0) m
    ctrl = uos.OperationalSpaceController(robot, coords, active=["y"], gains=uos.PIDGains.triple_pole(args.pole))
    log = uos.simulate(robot, ctrl, q0, None, duration=3.0, reference=uos.Step([0.05]))  # y -> 0.05 m
    print(f"final error of y: {abs(log.error[-1, 0]):.2e} m, peak torque {np.abs(log.tau).max():.1f} N m")
    print("wrote", plot_response(log, args.out / "arai2dof_step.png", title="arai2dof: y step"))


if __name__ == "__main__":
    main()
