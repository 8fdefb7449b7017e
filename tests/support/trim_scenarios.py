"""Runs of ``simulate`` through every per-period path the loop's trims touched (review 6), on arms other than the
paper's: ur5, panda, planar3 with two passive joints, a random planar URDF chain, xarm7 and a stiff chain; the
singularity policies (raise / brake / switch), brakes with delays, sensors that are not exact, joint limits, a
torque limit, the automatic step and the energy guard ending a run, a NaN torque, hardware, a disturbance, a stop
rule, both engines.

``python tests/support/trim_scenarios.py OUT.pkl WORKDIR [NAME ...]`` (``PYTHONPATH`` at a checkout) writes every
scenario's outcome to ``OUT.pkl`` (:func:`outcome`; the generated URDFs in WORKDIR, whose path the logs' meta
records): ``tests/test_review6_trims.py`` compares two checkouts' bit for bit.
"""

from __future__ import annotations

import os
import pickle
import sys
import tempfile

import numpy as np

import underactuated_os as uos
from underactuated_os.controllers.supervisor import TrackingSupervisor
from underactuated_os.model.chains import write_planar_chain
from underactuated_os.simulation import Brakes, MinimumJerk, simulate
from underactuated_os.simulation.hardware import Encoder, Hardware, Motor
from underactuated_os.simulation.sensors import Sensor
from underactuated_os.studies.arms import ARM_SCENARIOS, arm_coordinates


def dump(log) -> dict:
    """Every field of a log: arrays as copies, the rest (events, meta, names) as their repr."""
    return {k: x.copy() if isinstance(x, np.ndarray) else repr(x) for k, x in vars(log).items()}


def outcome(fn) -> tuple:
    """``("ok", dump)`` of the run, or ``("err", type name, message, dump of the attached log or None)``."""
    try:
        return ("ok", dump(fn()))
    except Exception as e:  # noqa: BLE001 - every outcome is compared
        log = getattr(e, "log", None)
        return ("err", type(e).__name__, str(e), None if log is None else dump(log))


class Kick(TrackingSupervisor):
    """The tracking supervisor with its torque scaled by ``factor`` in ``[t0, t1)`` [s] (NaN: a NaN torque)."""

    def __init__(self, *args, t0: float, t1: float, factor: float, **kwargs):
        super().__init__(*args, **kwargs)
        self.t0, self.t1, self.factor = t0, t1, factor

    def step(self, t, q, v, brake_engaged):
        out = super().step(t, q, v, brake_engaged)
        if self.t0 <= t < self.t1:
            out.tau = np.asarray(out.tau) * self.factor
        return out


def _arm(name: str):
    sc = ARM_SCENARIOS[name]
    r = uos.load_robot(sc.robot, passive=list(sc.passive))
    c = arm_coordinates(r)
    ctrl = uos.OperationalSpaceController(r, c, list(c.names[: r.n_active]), uos.PIDGains.triple_pole(10.0))
    q0 = r.configuration(np.array(sc.q0))
    x0 = c.value(q0)[ctrl.active_rows]
    goal = x0.copy()
    goal[0] += 0.01
    return r, ctrl, q0, MinimumJerk(x0, goal, 0.3)


def _stack_move(robot, coords, q, step, gains=10.0):
    ctrl = uos.OperationalSpaceController(robot, coords, list(coords.names[: robot.n_active]),
                                          uos.PIDGains.triple_pole(gains))
    x0 = coords.value(q)[ctrl.active_rows]
    return ctrl, MinimumJerk(x0, x0 + np.asarray(step, dtype=float), 0.5)


def scenarios(workdir: str) -> dict:
    """The scenarios by name, each a zero-argument callable returning a log; files are written to ``workdir``."""
    S = {}
    ur5, uctrl, uq0, uref = _arm("ur5")
    S["ur5_sensor_brakes_limit"] = lambda: simulate(
        ur5, uctrl, uq0, None, 0.3, reference=uref, torque_limit=3.0,
        sensor=Sensor(counts_per_rev=4096, position_noise_std=1e-5, velocity_noise_std=1e-4, seed=3),
        brakes=Brakes(engaged=True, release_at=0.05, release_delay=0.013, engage_at=0.2, engage_delay=0.021))
    S["ur5_compiled_quantized"] = lambda: simulate(ur5, uctrl, uq0, None, 0.2, reference=uref, engine="compiled",
                                                   sensor=Sensor(counts_per_rev=2048))
    panda, pctrl, pq0, pref = _arm("panda")  # its joint 4 starts beyond its upper position limit
    S["panda_limits"] = lambda: simulate(panda, pctrl, pq0, None, 0.3, reference=pref)
    S["panda_limits_noise_torque_limit"] = lambda: simulate(
        panda, pctrl, pq0, None, 0.2, reference=pref, torque_limit=[5, 5, 1, 5, 5, 5],
        sensor=Sensor(position_noise_std=1e-4, seed=1))

    p3 = uos.load_robot("planar3", passive=["joint2", "joint3"])
    c3 = uos.Cartesian(p3, axes="xy")
    q3 = p3.configuration(np.array([0.3, 0.9, -0.7]))

    def ctl3(active, threshold=None):
        kw = {} if threshold is None else {"singularity_threshold": threshold}
        return uos.OperationalSpaceController(p3, c3, active, uos.PIDGains.triple_pole(8.0), **kw)

    mx, my = (ctl3([a]).measure(q3) for a in "xy")
    threshold = float(np.sqrt(mx * my))  # between the two: the weaker component singular, the other regular
    sing, other = ("x", "y") if mx < my else ("y", "x")
    x3 = c3.value(q3)

    def ref3(a):
        k = "xy".index(a)
        return MinimumJerk(x3[[k]], x3[[k]] + 0.02, 0.3)

    S["p3_raise"] = lambda: simulate(p3, ctl3([sing], threshold), q3, None, 0.2, reference=ref3(sing))
    S["p3_brake"] = lambda: simulate(p3, ctl3([sing], threshold), q3, None, 0.2, reference=ref3(sing),
                                     policy="brake", brakes=Brakes(engage_delay=0.01))
    for engine in ("pinocchio", "compiled"):
        S[f"p3_switch_{engine}"] = lambda engine=engine: simulate(
            p3, ctl3([sing], threshold), q3, None, 0.3, reference=ref3(sing), policy="switch", switch_to=[other],
            engine=engine)
        S[f"p3_nan_torque_{engine}"] = lambda engine=engine: simulate(
            p3, Kick(ctl3([other]), ref3(other), t0=0.1, t1=0.11, factor=np.nan), q3, None, 0.3, engine=engine)
    S["p3_brake_schedule"] = lambda: simulate(
        p3, ctl3([other]), q3, None, 0.25, reference=ref3(other),
        brakes=Brakes(engaged=False, engage_at=0.1, engage_delay=0.02, release_at=0.2, release_delay=0.01))

    rng = np.random.default_rng(7)
    path = write_planar_chain(os.path.join(workdir, "chain4.urdf"), 4, lengths=list(rng.uniform(0.15, 0.4, 4)),
                              masses=list(rng.uniform(0.3, 2.0, 4)), passive=["joint2"],
                              damping={"joint1": 0.5, "joint3": 0.2})
    ch = uos.load_robot(path)
    qc = ch.configuration(np.array([0.4, 0.6, -0.5, 0.3]))
    ctrl_c, refc = _stack_move(ch, uos.Stack(uos.Cartesian(ch, axes="xy"), uos.JointCoordinates(ch, ["joint3"])),
                               qc, [0.01, -0.01, 0.02])
    S["chain_plain"] = lambda: simulate(ch, ctrl_c, qc, None, 0.4, reference=refc)
    S["chain_kick"] = lambda: simulate(ch, Kick(ctrl_c, refc, t0=0.1, t1=0.104, factor=30.0), qc, None, 0.3)
    S["chain_kick_explicit"] = lambda: simulate(ch, Kick(ctrl_c, refc, t0=0.1, t1=0.104, factor=30.0), qc, None,
                                                0.3, substeps=4)
    S["chain_hardware"] = lambda: simulate(
        ch, ctrl_c, qc, None, 0.3, reference=refc, brakes=Brakes(engaged=True, release_at=0.05, release_delay=0.02),
        hardware=Hardware(motors=Motor(time_constant_s=0.002, noise_std_N_m=0.01),
                          encoders=Encoder(counts_per_rev=8192), seed=2))
    S["chain_compiled_stop"] = lambda: simulate(ch, ctrl_c, qc, None, 0.4, reference=refc, engine="compiled",
                                                stop_when=lambda t, q, v, out: "late" if t >= 0.25 else None)
    S["chain_disturbance"] = lambda: simulate(ch, ctrl_c, qc, None, 0.2, reference=refc,
                                              disturbance=lambda t, q, v: np.full(4, 0.3 if t > 0.1 else 0.0))

    ur5e = uos.load_robot("ur5", passive=["elbow_joint"])  # falls: the energy guard ends the run
    qe = np.array([0.2, -0.9, 1.3, -1.9, 1.2, 0.3])
    ctrl_e, refe = _stack_move(ur5e, uos.Stack(uos.Cartesian(ur5e, axes="xyz"),
                                               uos.JointCoordinates(ur5e, ["wrist_2_joint", "wrist_3_joint"])),
                               qe, [0.003, -0.002, 0.004, 0.0, 0.0])
    S["ur5_falls"] = lambda: simulate(ur5e, ctrl_e, qe, duration=0.5, reference=refe, torque_limit=np.inf)
    S["ur5_falls_urdf_limit"] = lambda: simulate(ur5e, ctrl_e, qe, duration=0.5, reference=refe)
    xa = uos.load_robot("xarm7", passive=["joint3"], friction=0.0)  # stiff: the automatic step
    qx = xa.configuration(np.array([0.13, 1.48, 1.28, -0.01, 1.4, 0.8, -0.74]))
    ctrl_x, refx = _stack_move(xa, uos.Stack(uos.Cartesian(xa, axes="xyz"),
                                             uos.JointCoordinates(xa, list(xa.active_joints[-3:]))),
                               qx, [0.01, 0, 0, 0, 0, 0])
    S["xarm7_automatic"] = lambda: simulate(xa, ctrl_x, qx, duration=0.2, reference=refx)
    c3s = uos.planar_chain(3, masses=[1.0, 1.0, 0.05], lengths=[0.3, 0.3, 0.1], damping={"joint1": 0.5, "joint3": 1.0},
                           passive=["joint2"], directory=os.path.join(workdir, "chain3"))
    q3s = c3s.configuration(np.array([0.3, 1.2, -0.8]))
    ctrl_3, ref3s = _stack_move(c3s, uos.Cartesian(c3s, axes="xy"), q3s, [0.01, 0.0])
    for engine in ("pinocchio", "compiled"):
        S[f"chain3_stiff_{engine}"] = lambda engine=engine: simulate(c3s, ctrl_3, q3s, duration=0.3, reference=ref3s,
                                                                     engine=engine)
    S["chain3_stiff_kick"] = lambda: simulate(c3s, Kick(ctrl_3, ref3s, t0=0.1, t1=0.102, factor=50.0), q3s, None,
                                              0.3)
    return S


def main(out: str, workdir: str, names: list[str]) -> None:
    """Run the scenarios ``names`` (all when empty) and pickle their outcomes to ``out``."""
    S = scenarios(workdir)
    with open(out, "wb") as f:
        pickle.dump({k: outcome(S[k]) for k in (names or list(S))}, f)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else tempfile.mkdtemp(prefix="uos_trims_"), sys.argv[3:])
