"""What happens at a dynamic singularity, and what to do about it: the paper's arm drives y up into y's singular set.

The run is the same three times; only the singularity policy changes: 'raise' stops with an error naming the
components that are regular there, 'brake' engages the brake and holds, 'switch' makes x active instead (and falls
back to the brakes when no set is regular). Every decision is an event of the log, printed one line each.

Run: python examples/singularity_policy.py
"""

import argparse

import numpy as np

import underactuated_os as uos

argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()  # --help; the run writes no file

robot = uos.load_robot("arai2dof")
coords = uos.Cartesian(robot, axes="xy")
q0 = uos.inverse_kinematics(coords, [0.4, 0.0], np.array([-0.84, 1.68]))  # tip at (0.4, 0) m, elbow up
reference = uos.Ramp([0.0], 0.6, 0.8, fall=False)  # y rises at 0.6 m/s: the arm meets y's singular set near 0.2 s

for policy in ("raise", "brake", "switch"):
    ctrl = uos.OperationalSpaceController(robot, coords, ["y"], uos.PIDGains.triple_pole(10.0))
    print(f"--- policy {policy!r}")
    try:
        log = uos.simulate(robot, ctrl, q0, None, 1.0, reference=reference, policy=policy,
                           switch_to=["x"] if policy == "switch" else None, torque_limit=np.inf)
    except uos.DynamicSingularityError as e:
        print(f"stopped: {e}")
        continue
    for line in uos.simulation.event_lines(log, ("singularity", "brake", "switch", "switch_back", "fallback")):
        print(line)
    print(f"ran to t = {log.t[-1]:.3f} s; final mode {log.mode[-1]}, peak torque {np.abs(log.tau).max():.1f} N m")
