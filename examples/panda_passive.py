"""Panda (fingers locked), passive base joint, full tip pose active: a 1 cm tip move in closed loop."""

import sys

from underactuated_os.studies.arms import example_main

if __name__ == "__main__":
    sys.exit(example_main("panda", description=__doc__))
