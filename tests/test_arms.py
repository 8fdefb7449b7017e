"""The arms' scenarios (studies/arms.py): every URDF arm with a passive joint converges in closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from underactuated_os.studies.arms import ARM_SCENARIOS, run_arm_scenario

ARMS = list(ARM_SCENARIOS)


@pytest.mark.parametrize("name", ARMS)
def test_arm_closed_loop(name):
    log, robot, ctrl = run_arm_scenario(name)
    assert np.abs(log.error[-1]).max() < 1e-5
    assert log.measure.min() > 0.05
    assert np.ptp(log.q[:, robot.passive_idx]) > 0  # the passive joint moved by coupling only
    assert np.all(np.isfinite(log.tau))
