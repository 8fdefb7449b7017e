"""The simulation log (simulation/log.py): saved to .npz and .csv, read back the same."""

from __future__ import annotations

import numpy as np
from support.controllers import cartesian_controller

import underactuated_os as uos


def test_log_roundtrip_npz_and_csv(arai, q_start, tmp_path):
    log = uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.2, reference=uos.Step([0.05]),
                       brakes=uos.Brakes(engaged=True, release_at=0.05))
    npz, csv = log.save(tmp_path / "run")
    back = uos.SimulationLog.load(npz)
    for name in ("t", "q", "v", "tau", "p", "x_des", "xd_des", "error", "measure", "brake", "mode"):
        np.testing.assert_array_equal(getattr(back, name), getattr(log, name))
    assert back.events == log.events and back.component_names == ["x", "y"]
    assert back.meta["plant"] == "arai2dof"
    lines = csv.read_text().splitlines()
    assert lines[1].startswith("t_s,q_joint1,q_joint2,v_joint1,v_joint2,tau_joint1,p_x,p_y,xdes_y")
    assert len(lines) == 2 + len(log)
    assert not list(tmp_path.glob(".*tmp"))
