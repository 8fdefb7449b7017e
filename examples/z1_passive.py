"""Unitree Z1 with a passive last wrist joint: a 1 cm tip move in closed loop, with a plot."""

import sys

from underactuated_os.studies.arms import example_main

if __name__ == "__main__":
    sys.exit(example_main("z1", description=__doc__))
