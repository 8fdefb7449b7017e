"""The compiled loop: an operational-space controller's law and its plant's dynamics in C, a whole run in one
call (:meth:`CompiledLoop.run`) or one command per call (:meth:`CompiledLoop.step`, :meth:`CompiledLoop.step_into`).

Scope: Cartesian and joint coordinates (and stacks of them), no brakes, sensors or singularity policies (the
compiled loop reports the singularity measure but does not stop).
"""

from __future__ import annotations

import ctypes
import hashlib
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ...exceptions import CompiledBackendError, InvalidArgument
from ...model import Robot
from ...simulation.log import SimulationLog
from ...simulation.run_size import check_run_size, run_periods
from .build import build_extension, build_library, compiler
from .model_data import check_no_continuous_joints, loop_source

__all__ = ["CompiledLoop", "compile_loop"]


class CompiledLoop:
    """A compiled control law and plant: :meth:`run` simulates a whole run in one call, :meth:`step` one command.

    Built by :func:`compile_loop`.
    """

    def __init__(self, lib_path: Path, controller, plant: Robot, control_dt: float, substeps: int):
        self.lib = ctypes.CDLL(str(lib_path))
        self.lib_path = lib_path
        self.extension = None
        self.controller = controller
        self.plant = plant
        self.control_dt = control_dt
        self.substeps = substeps
        self.nv = plant.nv
        self.r = plant.n_active
        self.k = controller.coords.size
        P = ctypes.POINTER(ctypes.c_double)
        self.lib.uos_run.argtypes = [ctypes.c_int] + [P] * 12
        self.lib.uos_run.restype = ctypes.c_int
        self.lib.uos_step.argtypes = [P] * 10
        self.lib.uos_step.restype = ctypes.c_int
        # preallocated buffers for step()
        self._in = {n: np.zeros(s) for n, s in (("q", self.nv), ("v", self.nv), ("x", self.r), ("xd", self.r),
                                                 ("xdd", self.r), ("integral", self.r))}
        self._out = {n: np.zeros(s) for n, s in (("tau", self.r), ("integral", self.r), ("p", self.k),
                                                  ("measure", 1))}
        self._ptr = {**{("in", n): a.ctypes.data_as(P) for n, a in self._in.items()},
                     **{("out", n): a.ctypes.data_as(P) for n, a in self._out.items()}}

    def step(self, q, v, x_des, xd_des=None, xdd_des=None) -> np.ndarray:
        """One control step, returning tau, shape (r,).

        It updates the controller's integrator like :meth:`OperationalSpaceController.command`.
        """
        ins = self._in
        ins["q"][:] = q
        ins["v"][:] = v
        ins["x"][:] = x_des
        ins["xd"][:] = 0.0 if xd_des is None else xd_des
        ins["xdd"][:] = 0.0 if xdd_des is None else xdd_des
        ins["integral"][:] = self.controller.pid.integral
        p = self._ptr
        self.lib.uos_step(p["in", "q"], p["in", "v"], p["in", "x"], p["in", "xd"], p["in", "xdd"],
                          p["in", "integral"], p["out", "tau"], p["out", "integral"], p["out", "p"],
                          p["out", "measure"])
        self.controller.pid.integral[:] = self._out["integral"]
        return self._out["tau"].copy()

    def step_into(self, q, v, x_des, xd_des, xdd_des, tau_out) -> float:
        """One control step through the CPython extension (no copies, no ``ctypes``): writes tau into ``tau_out``
        and advances the controller's integrator in place; returns the singularity measure (Hadamard ratio).

        All arguments are contiguous float64 arrays: q, v shape (nv,), the reference and ``tau_out`` shape (r,).
        Falls back to :meth:`step` where the extension could not be built (no Python headers).
        """
        if self.extension is None:
            tau_out[:] = self.step(q, v, x_des, xd_des, xdd_des)
            return float(self._out["measure"][0])
        try:
            return self.extension.step(q, v, x_des, xd_des, xdd_des, self.controller.pid.integral, tau_out)
        except (TypeError, ValueError) as e:  # the extension checks types, sizes and contiguity
            raise InvalidArgument("CompiledLoop.step_into's arrays", str(e),
                                  f"contiguous float64 arrays: q and v of shape ({self.nv},), x_des, xd_des, xdd_des "
                                  f"and tau_out of shape ({self.r},)",
                                  "Convert with np.ascontiguousarray(a, dtype=float), or call step().") from e

    def run(self, q0, v0, duration: float, reference) -> SimulationLog:
        """Simulate ``duration`` seconds from (q0, v0) following ``reference(t) -> (x, xd, xdd)``, in one C call.

        The log has the fields, names and ``meta`` keys of :func:`~underactuated_os.simulation.simulate`'s
        (:meth:`SimulationLog.empty`), with ``meta["engine"] == "compiled"``.
        """
        n = run_periods(duration, self.control_dt)
        check_run_size(self.plant, len(self.controller.coords.names), n, self.substeps, value=duration)
        N = n + 1
        r, nv = self.r, self.nv
        c = self.controller
        log = SimulationLog.empty(self.plant, c, N, {"control_dt_s": self.control_dt, "substeps": self.substeps,
                                                     "duration_s": duration, "engine": "compiled"})
        log.t[:] = np.arange(N) * self.control_dt
        refs = [reference(tt) for tt in log.t]
        x, xd, xdd = (np.array([np.asarray(ref[j], dtype=float).reshape(r) for ref in refs]) for j in range(3))
        integral = np.array(c.pid.integral, dtype=float)
        P = ctypes.POINTER(ctypes.c_double)
        args = [np.ascontiguousarray(a) for a in (np.asarray(q0, float), np.zeros(nv) if v0 is None else
                                                  np.asarray(v0, float), x, xd, xdd, integral)]
        # the C loop writes every row of these (fresh, contiguous float64 arrays of the log)
        outs = [log.q, log.v, log.tau, log.p, log.error, log.measure]
        rc = self.lib.uos_run(N, *[a.ctypes.data_as(P) for a in args + outs])
        if rc != 0:
            raise CompiledBackendError(f"the compiled loop failed (code {rc})")
        c.pid.integral[:] = args[5]
        log.x_des[:] = x
        log.xd_des[:] = xd
        log.mode[:] = "operational"
        return log


def compile_loop(controller, plant: Robot | None = None, control_dt: float | None = None,
                 substeps: int = 4) -> CompiledLoop:
    r"""Generate, compile and load the control law of ``controller`` and the dynamics of ``plant``.

    The log of :meth:`CompiledLoop.run` matches :func:`~underactuated_os.simulation.simulate` (same hold, same
    RK4) up to floating-point round-off; its last row repeats the last command. The C source is the kernel's loops
    over joints with the robots' parameters as data (:mod:`.model_data`), so its size grows linearly with the
    number of joints; the library is cached on disk by a hash of the source (:func:`.build.cache_dir`).

    Args:
        controller: an :class:`~underactuated_os.controllers.OperationalSpaceController` on Cartesian and/or joint
            coordinates.
        plant: the simulated robot (default: the controller's model).
        control_dt: control period [s] (default: the controller's ``dt``).
        substeps: RK4 substeps per period.

    Raises:
        CompiledBackendError: unsupported joints or coordinates, or no C compiler.
    """
    plant = controller.robot if plant is None else plant
    check_no_continuous_joints(controller.robot, plant)
    dt = controller.dt if control_dt is None else float(control_dt)
    source = loop_source(controller, plant, dt, int(substeps))
    cc = compiler()
    digest = hashlib.sha256(source.encode()).hexdigest()[:16]
    tmp = Path(tempfile.mkdtemp(prefix="uos_cg_"))
    try:
        # one compilation: the extension module also exports uos_run / uos_step for ctypes; a plain library only
        # where the extension cannot be built (no Python headers)
        extension = build_extension(cc, source, digest, tmp)
        lib = Path(extension.__file__) if extension is not None else build_library(cc, source, f"uos_{digest}", tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    loop = CompiledLoop(lib, controller, plant, dt, int(substeps))
    loop.extension = extension
    return loop
