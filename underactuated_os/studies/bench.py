"""Speed measurements: the control step, the simulator and the singularity map, as ratios to a same-run baseline.

Absolute times drift on shared machines, so every number is reported as a ratio to a baseline timed in the same
run, interleaved with the measured code round by round (:func:`~.baselines.interleaved`), the median over rounds: a
bare ``pin.computeAllTerms(model, data, q, v)`` on the same robot for the control step, a tight rewrite of the law
(:class:`~.baselines.TightLaw`), the calls a control period cannot avoid (:func:`~.baselines.period_floor`) and the
peers a user would pick instead (:mod:`.peers`: the same controller on a bare MuJoCo loop and in Drake) for the
simulator. Used by ``benchmarks/`` (pytest-benchmark) and by ``uos bench``, which regenerates the README's table.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dgesv as _dgesv

from ..controllers import OperationalSpaceController, PIDGains
from ..coordinates import Cartesian
from ..exceptions import InvalidArgument
from ..model import Robot, load_robot

__all__ = [
    "BENCH_ROBOTS",
    "COMPILED",
    "REAL_TIME_TARGET",
    "SIM_PEER_TARGETS",
    "control_step_tight",
    "floor_sentence",
    "machine_load",
    "simulator_peers",
    "speed_markdown",
    "StepCase",
    "control_step_case",
    "markdown",
    "compiled_rows",
    "compiled_simulator_speed",
    "median_time",
    "ratio_table",
    "simulator_speed",
    "singularity_map_time",
    "update_readme",
]

BENCH_ROBOTS: dict[str, tuple[str, list[str] | None]] = {
    "arai2dof": ("arai2dof", None),
    "planar3 (1 passive)": ("planar3", None),
    "planar3 (2 passive)": ("planar3", ["joint2", "joint3"]),
    "ur5 (1 passive)": ("ur5", ["wrist_3_joint"]),
    "panda (2 passive)": ("panda", ["panda_joint1", "panda_joint7"]),
}
"""The robots of the speed targets: (source, passive joints)."""

SIM_PEER_TARGETS = {"mujoco loop": 1.2, "drake": 2.0}
"""How many times faster than each peer ``simulate`` should run the Fig. 6(a) step (issue 17)."""
TIGHT_TARGET = 1.1
"""The control step's time may be at most this multiple of the tight rewrite's (:class:`~.baselines.TightLaw`)."""
REAL_TIME_TARGET = 50.0
"""How many times real time ``simulate`` should run the Fig. 6(a) step (issue 17)."""
MUJOCO_CHECKS_TARGET = 0.10
"""The MuJoCo engine's own checks may cost at most this fraction of its run time."""


def median_time(f: Callable[[], object], *, batch: int = 200, repeats: int = 15) -> float:
    """Median over ``repeats`` batches of the time of one call of ``f`` [s] (one warm-up call first)."""
    f()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(batch):
            f()
        times.append((time.perf_counter() - t0) / batch)
    return float(np.median(times))


@dataclass
class StepCase:
    """A robot, its controller and a state for timing one control step."""

    label: str
    robot: Robot
    controller: OperationalSpaceController
    q: np.ndarray
    v: np.ndarray
    x_des: np.ndarray

    def step(self):
        """One control step: dynamics terms, coordinates and torque."""
        return self.controller.command(self.q, self.v, self.x_des)

    def baseline(self):
        """The baseline: one bare ``pin.computeAllTerms``."""
        return pin.computeAllTerms(self.robot.model, self._data, self.q, self.v)

    def floor(self):
        """The calls that any evaluation of the law from Python has to make, and nothing else: the dynamics terms,
        the tip's Jacobian, Jdot v and position, and one LAPACK solve of the n x n system.
        """
        m, d, fid = self.robot.model, self._data, self._fid
        pin.computeAllTerms(m, d, self.q, self.v)
        pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
        pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
        pin.updateFramePlacement(m, d, fid)
        return _dgesv(self._A, self._rhs)

    def __post_init__(self):
        self._data = self.robot.model.createData()
        self._fid = self.robot.frame_id(self.robot.tip)
        self._A = np.eye(self.robot.nv) + 0.1
        self._rhs = np.ones(self.robot.nv)


def control_step_case(label: str, robot: Robot) -> StepCase:
    """A well-conditioned state and controller for ``robot`` (planar arms: tip x, y; 3-D arms: the arm scenario's
    coordinates).
    """
    from .arms import arm_coordinates

    planar = robot.name in ("arai2dof", "planar3") or robot.name.startswith("chain")
    coords = Cartesian(robot, axes="xy"[: min(2, robot.n_active)]) if planar else arm_coordinates(robot)
    if planar and robot.n_active > coords.size:
        from ..coordinates import JointCoordinates, Stack

        coords = Stack(coords, JointCoordinates(robot, list(robot.active_joints[-(robot.n_active - 2):])))
    ctrl = OperationalSpaceController(robot, coords, list(coords.names[: robot.n_active]), PIDGains.triple_pole(10.0),
                                      singularity_threshold=0.0, kinematic_threshold=0.0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        q = robot.configuration(rng.uniform(-1.5, 1.5, robot.nv))
        if min(ctrl.measures(q)) > 0.05:
            break
    v = rng.uniform(-0.5, 0.5, robot.nv)
    return StepCase(label, robot, ctrl, q, v, coords.value(q)[ctrl.active_rows] + 0.001)


def ratio_table(chains: range = range(2, 13)) -> list[dict]:
    """Time the control step of every robot of :data:`BENCH_ROBOTS` and of n-link chains against the baseline."""
    from ..model.chains import planar_chain

    cases = [control_step_case(label, load_robot(src, passive=p)) for label, (src, p) in BENCH_ROBOTS.items()]
    for n in chains:
        cases.append(control_step_case(f"chain{n} (1 passive)", planar_chain(n, passive=[f"joint{n}"])))
    from .baselines import interleaved, ratio

    rows = []
    for c in cases:
        t = interleaved({"base": c.baseline, "step": c.step, "floor": c.floor}, rounds=15)
        rows.append({"robot": c.label, "nv": c.robot.nv, "r": c.robot.n_active,
                     "baseline_us": t["base"]["median_s"] * 1e6, "step_us": t["step"]["median_s"] * 1e6,
                     "ratio": ratio(t, "step", "base"), "floor_ratio": ratio(t, "floor", "base")})
    return rows


def machine_load() -> str:
    """The 1-, 5- and 15-minute load averages and the number of cores, for the table."""
    import os

    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} / {five:.2f} / {fifteen:.2f} on {os.cpu_count()} cores"


def control_step_tight(rounds: int = 31) -> dict:
    """The control step on arai2dof (x active) against a tight rewrite of its law with the same checks and calls
    (bitwise the same) and a scalar path (Python floats, not bitwise), interleaved with ``computeAllTerms``:
    ``{name: time [us]}`` and the ratios ``command / tight``, ``command / scalar``, each to computeAllTerms.
    """
    from .baselines import ScalarLaw, TightLaw, interleaved, ratio

    case = control_step_case("arai2dof", load_robot("arai2dof"))
    ctrl, q, v, x = case.controller, case.q, case.v, np.ascontiguousarray(case.x_des, dtype=float)
    zero = np.zeros(1)
    tight, scalar = TightLaw(ctrl).step, ScalarLaw(ctrl).step
    t = interleaved({"computeAllTerms": case.baseline, "command": lambda: ctrl.command(q, v, x, zero, zero),
                     "tight": lambda: tight(q, v, x, zero, zero), "scalar": lambda: scalar(q, v, x, zero, zero)},
                    rounds=rounds)
    out = {f"{k}_us": t[k]["median_s"] * 1e6 for k in t}
    out.update({"command_over_tight": ratio(t, "command", "tight"),
                "command_over_scalar": ratio(t, "command", "scalar"),
                **{f"{k}_over_cat": ratio(t, k, "computeAllTerms") for k in ("command", "tight", "scalar")}})
    return out


def simulator_peers(rounds: int = 7) -> dict:
    """``simulate`` on the Fig. 6(a) step, with the Python plant and with the compiled one (``engine="compiled"``,
    when a C compiler is there), against its peers and baselines, interleaved round by round: the bare MuJoCo
    loop and Drake (when installed) with the same controller (:mod:`.peers`), the MuJoCo engine with and without
    its own checks, and the call floor of 1500 periods (:func:`~.baselines.period_floor`).

    Returns:
        ``{"real_time_factor": {name: simulated s per CPU s}, "faster_than": {peer: peer time / simulate time
        (Python plant)}, "faster_than_compiled": {peer: peer time / compiled-plant simulate time} (empty without
        the compiled plant), "floor_share": the call floor's time / simulate's, "mujoco_checks_fraction": the
        checks' share of the MuJoCo engine's time, "load": machine_load(), "rounds"}``.
    """
    from ..engines.mujoco import MujocoPlant
    from ..exceptions import CompiledBackendError
    from .baselines import interleaved, period_floor, ratio
    from .paper.experiments import setup_experiment
    from .peers import DrakeLoop, MujocoLoop, drake_available

    s = setup_experiment("fig6a")
    duration = s.experiment.duration_s
    n_periods = int(round(duration / s.controller.dt))
    floor = period_floor(s)

    def floor_run():
        for _ in range(n_periods):
            floor()

    import mujoco

    class UncheckedMujoco(MujocoPlant):  # the MuJoCo engine without its per-substep checks
        def _period(self, messages):
            mujoco.mj_step(self.model, self.data, self.step.substeps)
            return True

    # both engines built once (a run by name would build its MuJoCo model inside the timing)
    checked, unchecked = MujocoPlant(s.plant, s.controller.dt, None), UncheckedMujoco(s.plant, s.controller.dt, None)
    fns = {"simulate": s.simulate}
    try:
        s.simulate(engine="compiled", duration=s.controller.dt)  # compiles the plant (cached), outside the timing
        fns[COMPILED] = lambda: s.simulate(engine="compiled")
    except (ImportError, CompiledBackendError):  # no C compiler: the Python plant's rows only
        pass
    fns.update({"call floor": floor_run, "mujoco loop": MujocoLoop(s).run,
                "mujoco engine": lambda: s.simulate(engine=checked),
                "mujoco engine, no checks": lambda: s.simulate(engine=unchecked)})
    if drake_available():
        fns["drake"] = DrakeLoop(s).run
    load_before = machine_load()
    t = interleaved(fns, rounds=rounds)
    peers = [k for k in ("mujoco loop", "drake") if k in t]
    return {"real_time_factor": {k: duration / t[k]["median_s"] for k in t},
            "faster_than": {k: ratio(t, k, "simulate") for k in peers},
            "faster_than_compiled": {k: ratio(t, k, COMPILED) for k in peers} if COMPILED in t else {},
            "floor_share": ratio(t, "call floor", "simulate"),
            "mujoco_checks_fraction": 1.0 - ratio(t, "mujoco engine, no checks", "mujoco engine"),
            "load": f"{load_before} before, {machine_load()} after", "rounds": rounds}


COMPILED = "simulate, compiled plant"
"""The name of ``simulate(..., engine="compiled")`` in :func:`simulator_peers`."""


def floor_sentence(simulate_x: float, floor_x: float, floor_share: float) -> str:
    """What the Python plant's call floor (``floor_x`` x real time, ``floor_share`` of ``simulate``'s time) says of
    the :data:`REAL_TIME_TARGET` for ``simulate`` (``simulate_x`` x real time), as measured: below the floor the
    target is out of reach; above it, by how much the rest of the period would have to shrink.
    """
    head = (f"its call floor alone runs at {floor_x:.1f} x, and it takes {100 * floor_share:.0f} % of `simulate`'s "
            "time")
    if simulate_x >= REAL_TIME_TARGET:
        return f"The Python plant reaches {REAL_TIME_TARGET:g} x real time here ({simulate_x:.1f} x): {head}"
    if floor_x <= REAL_TIME_TARGET:
        return f"The Python plant cannot reach {REAL_TIME_TARGET:g} x real time here: {head}"
    rest, allowed = 1.0 / simulate_x - 1.0 / floor_x, 1.0 / REAL_TIME_TARGET - 1.0 / floor_x
    return (f"The Python plant runs below {REAL_TIME_TARGET:g} x real time here ({simulate_x:.1f} x): {head}; "
            f"{REAL_TIME_TARGET:g} x would need the rest of its period (all but those calls) {rest / allowed:.1f} x "
            "shorter")


def speed_markdown(peers: dict, tight: dict) -> str:
    """The simulator's and the control step's lines of the README's speed table."""
    rtf = peers["real_time_factor"]
    compiled = peers.get("faster_than_compiled") or {}
    lines = ["| Fig. 6(a) run (3 s, 2 ms hold, 0.5 ms steps) | x real time | Python-plant `simulate` is faster by "
             "(target) | compiled-plant `simulate` is faster by (target) |", "|---|---|---|---|"]
    for name, label in (("simulate", "`simulate` (Python plant, every check on)"),
                        (COMPILED, "`simulate(engine=\"compiled\")` (the plant's period in C, the rest as above)"),
                        ("call floor", "the Python plant's call floor (the Pinocchio/BLAS calls of 1500 periods, "
                                       "nothing else)"),
                        ("mujoco loop", "same controller, bare MuJoCo loop (RK4 0.5 ms)"),
                        ("drake", "same controller as a Drake LeafSystem, MultibodyPlant (RK3 0.5 ms)"),
                        ("mujoco engine", "`simulate(engine=\"mujoco\")`"),
                        ("mujoco engine, no checks", "the same without its divergence checks and warning capture")):
        if name not in rtf:
            continue
        target = SIM_PEER_TARGETS.get(name)
        cells = []
        for f in (peers["faster_than"].get(name), compiled.get(name)):
            cells.append(f"{f:.2f} (>= {target})" if f is not None else "-")
        lines.append(f"| {label} | {rtf[name]:.1f} | {cells[0]} | {cells[1]} |")
    if "drake" not in rtf:
        lines.append("| Drake | not installed (`pip install \".[peers]\"`) | - | - |")
    plant = (f"; with the plant's period compiled (`engine=\"compiled\"`) `simulate` runs at {rtf[COMPILED]:.1f} x"
             if COMPILED in rtf else "")
    lines += ["", f"{floor_sentence(rtf['simulate'], rtf['call floor'], peers['floor_share'])}"
              f"{plant}. The MuJoCo engine's own checks: {100 * peers['mujoco_checks_fraction']:.1f} % of its run "
              f"time (target <= {100 * MUJOCO_CHECKS_TARGET:.0f} %).",
              "",
              f"Control step on arai2dof (x active): `command` {tight['command_us']:.2f} us = "
              f"{tight['command_over_tight']:.2f} x a tight rewrite with the same checks and calls (target <= "
              f"{TIGHT_TARGET}; {tight['tight_us']:.2f} us, the same bits), {tight['command_over_scalar']:.2f} x the "
              f"scalar path on Python floats ({tight['scalar_us']:.2f} us, not the same bits: OpenBLAS fuses the "
              f"multiply-adds); computeAllTerms {tight['computeAllTerms_us']:.2f} us.",
              "",
              f"Medians over {peers['rounds']} interleaved rounds of CPU time; {peers['load']}."]
    return "\n".join(lines)


def simulator_speed(repeats: int = 5, engine: str = "pinocchio") -> dict:
    """Real-time factor of ``simulate`` on arai2dof (2 ms hold, RK4 at 0.5 ms) for the Fig. 6(a) step: simulated
    seconds per second of the ``simulate`` call (the setup, URDF parsing and inverse kinematics, excluded), the
    median over ``repeats`` runs of the process's CPU time (:func:`~.baselines.interleaved`; the warm-up run
    compiles the plant), with the plant in Python (``"pinocchio"``) or compiled (``"compiled"``).
    """
    from .baselines import interleaved
    from .paper.experiments import setup_experiment

    s = setup_experiment("fig6a")
    log = s.simulate(engine=engine)
    t = interleaved({"simulate": lambda: s.simulate(engine=engine)}, rounds=repeats)["simulate"]["median_s"]
    return {"simulated_s": float(log.t[-1]), "wall_s": t, "real_time_factor": float(log.t[-1]) / t}


def singularity_map_time(source: str, passive: list[str] | None = None, n: int = 200) -> float:
    """Time [s] of an n x n dynamic-singularity map over the first two joints of a robot (median of 5)."""
    from ..singularity import singularity_map

    robot = load_robot(source, passive=passive)
    coords = Cartesian(robot, axes="xy")
    th = np.linspace(-np.pi, np.pi, n)
    grid = {robot.joint_names[0]: th, robot.joint_names[1]: th}
    active = list(coords.names[: robot.n_active]) if robot.n_active <= 2 else None
    if active is None:
        from ..coordinates import JointCoordinates, Stack

        coords = Stack(coords, JointCoordinates(robot, list(robot.active_joints[2:])))
        active = list(coords.names[: robot.n_active])
    return median_time(lambda: singularity_map(robot, coords, active, grid), batch=1, repeats=5)


def compiled_rows(labels=("arai2dof", "planar3 (2 passive)", "ur5 (1 passive)")) -> dict[str, float]:
    """Ratio of the compiled control step to ``pin.computeAllTerms``, per robot (empty without CasADi)."""
    try:
        from ..engines.compiled import compile_loop
    except ImportError:  # pragma: no cover
        return {}
    out = {}
    for label in labels:
        src, p = BENCH_ROBOTS[label]
        c = control_step_case(label, load_robot(src, passive=p))
        loop = compile_loop(c.controller)
        tau, zero = np.zeros(c.robot.n_active), np.zeros(c.robot.n_active)
        x = np.ascontiguousarray(c.x_des, dtype=float)
        t = median_time(lambda c=c, loop=loop, x=x, tau=tau, zero=zero: loop.step_into(c.q, c.v, x, zero, zero, tau),
                        batch=2000)
        out[label] = t / median_time(c.baseline, batch=2000)
    return out


def compiled_simulator_speed() -> float:
    """Real-time factor of the compiled loop on arai2dof (the Fig. 6(a) step, 3 s)."""
    from ..engines.compiled import compile_loop
    from ..kinematics import inverse_kinematics
    from ..simulation import Step
    from .paper.experiments import ELBOW_GUESS, START_XY_M

    r = load_robot("arai2dof")
    c = Cartesian(r)
    loop = compile_loop(OperationalSpaceController(r, c, ["y"], PIDGains.triple_pole(10.0)))
    q0 = inverse_kinematics(c, START_XY_M, ELBOW_GUESS)
    return 3.0 / median_time(lambda: loop.run(q0, None, 3.0, Step([0.05])), batch=1, repeats=5)


def markdown(rows: list[dict], sim: dict, maps: dict[str, float], compiled: dict[str, float] | None = None,
             compiled_sim: float | None = None, compiled_plant_sim: dict | None = None) -> str:
    """The speed table (in docs/speed.md, between :data:`README_MARKERS`)."""
    compiled = compiled or {}
    lines = ["| robot | joints | motors | computeAllTerms [us] | control step [us] | ratio to computeAllTerms | "
             "call floor | compiled ratio |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        comp = f"{compiled[r['robot']]:.1f}" if r["robot"] in compiled else "-"
        lines.append(f"| {r['robot']} | {r['nv']} | {r['r']} | {r['baseline_us']:.2f} | {r['step_us']:.1f} | "
                     f"{r['ratio']:.1f} | {r['floor_ratio']:.1f} | {comp} |")
    plant = (f", {compiled_plant_sim['real_time_factor']:.1f} x with the compiled plant (`engine=\"compiled\"`"
             ": the control loop, brakes and logs in Python)" if compiled_plant_sim else "")
    lines += ["", f"Simulator (arai2dof, Fig. 6(a), 2 ms hold, RK4 at 0.5 ms, the `simulate` call): "
              f"{sim['real_time_factor']:.1f} x real time in Python{plant}"
              + (f", {compiled_sim:.0f} x real time compiled (the whole run in one C call)." if compiled_sim else "."),
              "",
              "200 x 200 singularity maps: " + ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in maps.items())
              + " (target < 100 ms)."]
    return "\n".join(lines)


README_MARKERS = ("<!-- bench:start -->", "<!-- bench:end -->")
"""The lines between which :func:`update_readme` writes the speed table."""


def check_readme(readme_path) -> str:
    """The README's text, checked to hold the :data:`README_MARKERS` block (else :class:`InvalidArgument`)."""
    from pathlib import Path

    p = Path(readme_path)
    src = p.read_text()
    a, b = README_MARKERS
    if a not in src or b not in src:
        raise InvalidArgument("readme_path", str(p), f"the file has no {a} ... {b} block to update",
                              "Add the two markers where the table goes.")
    return src


def update_readme(readme_path, text: str) -> None:
    """Replace the block between ``<!-- bench:start -->`` and ``<!-- bench:end -->`` in the README."""
    from pathlib import Path

    from ..io import atomic_write_text

    p = Path(readme_path)
    src = check_readme(p)
    a, b = README_MARKERS
    head, rest = src.split(a, 1)
    _, tail = rest.split(b, 1)
    atomic_write_text(p, f"{head}{a}\n{text}\n{b}{tail}")
