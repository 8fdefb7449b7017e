"""SO-101 (gripper locked) with a passive wrist roll: a 1 cm tip move in closed loop, with a plot."""

import sys

from underactuated_os.studies.arms import example_main

if __name__ == "__main__":
    sys.exit(example_main("so101", description=__doc__))
