"""Speed measurements: the control step, the simulator and the singularity map, as ratios to a same-run baseline.

Absolute times drift on shared machines, so every number is reported as a ratio to a bare
``pin.computeAllTerms(model, data, q, v)`` on the same robot, timed in the same run (median of repeated batches).
Used by ``benchmarks/`` (pytest-benchmark) and by ``uos bench``, which regenerates the README's table.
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

CONTROL_STEP_TARGET = 3.5
"""Target of the control step, as a multiple of ``pin.computeAllTerms`` on the same robot."""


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
    rows = []
    for c in cases:
        base = median_time(c.baseline)
        step = median_time(c.step)
        floor = median_time(c.floor)
        rows.append({"robot": c.label, "nv": c.robot.nv, "r": c.robot.n_active, "baseline_us": base * 1e6,
                     "step_us": step * 1e6, "ratio": step / base, "floor_ratio": floor / base})
    return rows


def simulator_speed(repeats: int = 5, engine: str = "pinocchio") -> dict:
    """Real-time factor of ``simulate`` on arai2dof (2 ms hold, RK4 at 0.5 ms) for the Fig. 6(a) step: simulated
    seconds per wall-clock second of the ``simulate`` call (the setup, URDF parsing and inverse kinematics, excluded),
    the best of ``repeats`` runs, with the plant in Python (``"pinocchio"``) or compiled (``"compiled"``).
    """
    from .paper.experiments import setup_experiment

    s = setup_experiment("fig6a")
    walls = []
    for _ in range(repeats + 1):  # the first is a warm-up (and compiles the plant)
        t0 = time.perf_counter()
        log = s.simulate(engine=engine)
        walls.append(time.perf_counter() - t0)
    wall = min(walls[1:])
    return {"simulated_s": float(log.t[-1]), "wall_s": wall, "real_time_factor": float(log.t[-1]) / wall}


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
