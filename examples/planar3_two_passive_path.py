"""A 3-link arm with two passive joints and one motor keeps its tip on a straight line (Sec. IV-D)."""

import argparse
from pathlib import Path

import numpy as np

from underactuated_os import load_robot
from underactuated_os.studies.paper.paths import PLANAR3_GUESS, path_paths, run_path_experiment
from underactuated_os.viz.plots import plot_path_run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--speed", type=float, default=0.5, help="initial speed along the path [m/s]")
    parser.add_argument("--out", type=Path, default=Path("results") / "examples", help="output directory")
    args = parser.parse_args()

    robot = load_robot("planar3", passive=["joint2", "joint3"])  # joint1 is the only motor
    entry, log, tracker = run_path_experiment(robot, path_paths()["planar3_line"], speed=args.speed,
                                              q_guess=PLANAR3_GUESS, predict=False, duration=4.0)
    print(f"max deviation from the line {entry['max_deviation_m'] * 1e3:.4f} mm; {entry['stop']} after "
          f"{entry['travel_time_s']:.3f} s")
    path = path_paths()["planar3_line"]
    tips = np.array([tracker.cartesian.value(q) for q in log.q])
    png = plot_path_run(log, path.sample(200), args.out / "planar3_two_passive_path.png", tip_points=tips,
                        title="planar3, joints 2 and 3 passive: one motor keeps the tip on x = 0.5 m", t_release=0.3)
    print("wrote", png)


if __name__ == "__main__":
    main()
