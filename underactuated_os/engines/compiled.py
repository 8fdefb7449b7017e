r"""Optional compiled backend: the control law and the plant's dynamics generated to C with CasADi.

The robot's dynamics are rebuilt symbolically from its Pinocchio model (joint placements, axes, inertias, armature,
viscous friction, gravity) by the recursive Newton-Euler algorithm in spatial vectors,

.. math::

    v_i = {}^iX_{\lambda} v_\lambda + S_i \dot q_i, \quad
    a_i = {}^iX_{\lambda} a_\lambda + S_i \ddot q_i + v_i \times S_i \dot q_i, \quad
    f_i = I_i a_i + v_i \times^* I_i v_i, \quad
    \tau_i = S_i^T f_i + J_{m,i} \ddot q_i, \quad f_\lambda \mathrel{+}= {}^\lambda X_i^* f_i,

with :math:`a_0 = -g`; then :math:`M = \partial\tau/\partial\ddot q` and :math:`b = \tau(q, \dot q, 0) + D\dot q`.
Operational coordinates (Cartesian components of a frame and joint angles) and their Jacobian and
:math:`\dot J\dot q` follow by automatic differentiation, the control law is the square system of
:class:`~underactuated_os.controllers.OperationalSpaceController`, and the plant's zero-order-hold period is four
classical RK4 substeps, as in :func:`~underactuated_os.simulation.simulate`. CasADi writes C; gcc compiles it with
a small driver that loops over a whole run; ``ctypes`` calls it once per run (or once per control step).

Two entry points: :func:`compile_loop` (law and plant: a whole run in one C call) and :func:`compile_plant` (the
plant's control period only, which ``simulate(..., plant_backend="compiled")`` calls from the Python loop, so
brakes, launches, sensors and singularity policies all still apply).

Scope: revolute and prismatic joints (no continuous joints); for :func:`compile_loop`, Cartesian and joint
coordinates (and stacks of them), no brakes, sensors or singularity policies (the compiled loop reports the
singularity measure but does not stop). Requires ``pip install casadi`` and a C compiler (``cc``/``gcc``).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..coordinates import Cartesian, JointCoordinates, Stack
from ..exceptions import CompiledBackendError
from ..model import Robot
from ..simulation.integrators import rk4_step
from ..simulation.log import SimulationLog

__all__ = ["CompiledBackendError", "CompiledLoop", "CompiledPlant", "compile_loop", "compile_plant", "symbolic_terms"]


def _casadi():
    try:
        import casadi
    except ImportError as e:  # pragma: no cover - exercised only without casadi
        raise ImportError("the compiled backend needs CasADi: pip install casadi") from e
    return casadi


_AXES = {"JointModelRX": (0, 1.0), "JointModelRY": (1, 1.0), "JointModelRZ": (2, 1.0),
         "JointModelPX": (0, 1.0), "JointModelPY": (1, 1.0), "JointModelPZ": (2, 1.0)}


def _joint_axis(jm) -> tuple[str, np.ndarray]:
    short = jm.shortname()
    if short in _AXES:
        a = np.zeros(3)
        a[_AXES[short][0]] = 1.0
        return ("revolute" if short.startswith("JointModelR") else "prismatic"), a
    if short == "JointModelRevoluteUnaligned":
        return "revolute", np.array(jm.axis).reshape(3)
    if short == "JointModelPrismaticUnaligned":
        return "prismatic", np.array(jm.axis).reshape(3)
    raise CompiledBackendError(f"the compiled backend handles revolute and prismatic joints, not {short}")


def _rot(ca, axis: np.ndarray, angle):
    """Rodrigues rotation about a unit axis by a symbolic angle, as a 3x3 SX."""
    K = ca.SX(np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]))
    return ca.SX.eye(3) + ca.sin(angle) * K + (1 - ca.cos(angle)) * (K @ K)


def _kinematics(ca, robot: Robot, q):
    """World placements (R, p) of every joint frame, and the local (R, p) of each joint in its parent's frame."""
    m = robot.model
    world = [(ca.SX.eye(3), ca.SX.zeros(3))]
    local = [None]
    for i in range(1, m.njoints):
        jm = m.joints[i]
        kind, axis = _joint_axis(jm)
        X = m.jointPlacements[i]
        R0, p0 = ca.SX(X.rotation), ca.SX(X.translation)
        qi = q[jm.idx_q]
        if kind == "revolute":
            R, p = R0 @ _rot(ca, axis, qi), p0
        else:
            R, p = R0, p0 + R0 @ ca.SX(axis) * qi
        local.append((R, p, kind, axis))
        Rp, pp = world[m.parents[i]]
        world.append((Rp @ R, pp + Rp @ p))
    return world, local


def _inertia_times(ca, inertia, lin, ang):
    """Spatial inertia times a motion: f = m (v - c x w), n = I_c w + c x f."""
    c = ca.SX(np.array(inertia.lever))
    f = inertia.mass * (lin - ca.cross(c, ang))
    return f, ca.SX(np.array(inertia.inertia)) @ ang + ca.cross(c, f)


def _rnea(ca, robot: Robot, q, v, a, damping: bool = True):
    m = robot.model
    _, local = _kinematics(ca, robot, q)
    g = np.array(m.gravity.linear)
    vel = [(ca.SX.zeros(3), ca.SX.zeros(3))]
    acc = [(ca.SX(-g), ca.SX.zeros(3))]
    forces = [None] * m.njoints
    for i in range(1, m.njoints):
        R, p, kind, axis = local[i]
        lam = m.parents[i]
        iv = m.joints[i].idx_v
        s_lin = ca.SX(axis) if kind == "prismatic" else ca.SX.zeros(3)
        s_ang = ca.SX(axis) if kind == "revolute" else ca.SX.zeros(3)
        vl, wl = vel[lam]
        al, dwl = acc[lam]
        # motion transform parent -> child: (R^T (v - p x w), R^T w)
        w = R.T @ wl + s_ang * v[iv]
        vv = R.T @ (vl - ca.cross(p, wl)) + s_lin * v[iv]
        sv_lin, sv_ang = s_lin * v[iv], s_ang * v[iv]
        dw = R.T @ dwl + s_ang * a[iv] + ca.cross(w, sv_ang)
        av = R.T @ (al - ca.cross(p, dwl)) + s_lin * a[iv] + ca.cross(w, sv_lin) + ca.cross(vv, sv_ang)
        vel.append((vv, w))
        acc.append((av, dw))
        In = m.inertias[i]
        fa_lin, fa_ang = _inertia_times(ca, In, av, dw)
        fv_lin, fv_ang = _inertia_times(ca, In, vv, w)
        # v x* f = (w x f, w x n + v x f)
        forces[i] = [fa_lin + ca.cross(w, fv_lin), fa_ang + ca.cross(w, fv_ang) + ca.cross(vv, fv_lin)]
    tau = [None] * robot.nv
    for i in range(m.njoints - 1, 0, -1):
        R, p, kind, axis = local[i]
        iv = m.joints[i].idx_v
        f_lin, f_ang = forces[i]
        s = ca.SX(axis)
        tau[iv] = (ca.dot(s, f_lin) if kind == "prismatic" else ca.dot(s, f_ang)) + float(m.armature[iv]) * a[iv]
        lam = m.parents[i]
        if lam > 0:
            # force transform child -> parent: (R f, R n + p x R f)
            Rf = R @ f_lin
            forces[lam][0] = forces[lam][0] + Rf
            forces[lam][1] = forces[lam][1] + R @ f_ang + ca.cross(p, Rf)
    out = ca.vertcat(*tau)
    if damping:
        out = out + ca.SX(robot.damping) * v
    return out


def symbolic_terms(robot: Robot):
    """CasADi function ``(q, v) -> (M, b)`` of the robot (for tests against Pinocchio)."""
    ca = _casadi()
    if robot.nq != robot.nv:
        raise CompiledBackendError("the compiled backend does not handle continuous joints (nq > nv)")
    q, v, a = ca.SX.sym("q", robot.nv), ca.SX.sym("v", robot.nv), ca.SX.sym("a", robot.nv)
    tau = _rnea(ca, robot, q, v, a)
    M = ca.jacobian(tau, a)
    b = ca.substitute(tau, a, ca.SX.zeros(robot.nv))
    return ca.Function("terms", [q, v], [M, b])


def _coordinates(ca, coords, q, v):
    """Symbolic (value, J, Jdot v) of Cartesian / joint coordinates (and stacks of them)."""
    robot = coords.robot
    if isinstance(coords, Stack):
        parts = [_coordinates(ca, c, q, v) for c in coords.parts]
        return tuple(ca.vertcat(*[p[k] for p in parts]) for k in range(3))
    if isinstance(coords, JointCoordinates):
        value = ca.vertcat(*[q[i] for i in coords.v_indices])
    elif isinstance(coords, Cartesian):
        world, _ = _kinematics(ca, robot, q)
        f = robot.model.frames[coords.frame_id]
        R, p = world[f.parentJoint]
        pos = p + R @ ca.SX(np.array(f.placement.translation))
        value = ca.vertcat(*[pos[int(k)] for k in coords.axis_indices])
    else:
        raise CompiledBackendError(
            f"the compiled backend handles Cartesian and joint coordinates (and stacks), not {type(coords).__name__}")
    J = ca.jacobian(value, q)
    bias = ca.jacobian(J @ v, q) @ v
    return value, J, bias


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
        return self.extension.step(q, v, x_des, xd_des, xdd_des, self.controller.pid.integral, tau_out)

    def run(self, q0, v0, duration: float, reference) -> SimulationLog:
        """Simulate ``duration`` seconds from (q0, v0) following ``reference(t) -> (x, xd, xdd)``, in one C call."""
        n = int(round(duration / self.control_dt))
        N = n + 1
        r, nv, k = self.r, self.nv, self.k
        t = np.arange(N) * self.control_dt
        refs = [reference(tt) for tt in t]
        x, xd, xdd = (np.array([np.asarray(ref[j], dtype=float).reshape(r) for ref in refs]) for j in range(3))
        q = np.zeros((N, nv))
        v = np.zeros((N, nv))
        tau = np.zeros((N, r))
        p = np.zeros((N, k))
        err = np.zeros((N, r))
        meas = np.zeros(N)
        integral = np.array(self.controller.pid.integral, dtype=float)
        P = ctypes.POINTER(ctypes.c_double)
        args = [np.ascontiguousarray(a) for a in (np.asarray(q0, float), np.zeros(nv) if v0 is None else
                                                  np.asarray(v0, float), x, xd, xdd, integral)]
        outs = [q, v, tau, p, err, meas]
        rc = self.lib.uos_run(N, *[a.ctypes.data_as(P) for a in args + outs])
        if rc != 0:
            raise CompiledBackendError(f"the compiled loop failed (code {rc})")
        self.controller.pid.integral[:] = args[5]
        c = self.controller
        return SimulationLog(
            t=t, q=q, v=v, tau=tau, p=p, x_des=x, xd_des=xd, error=err, measure=meas,
            brake=np.zeros(N, dtype=bool), mode=np.full(N, "operational", dtype="<U16"),
            joint_names=list(self.plant.joint_names), active_joints=list(self.plant.active_joints),
            component_names=list(c.coords.names), active_components=list(c.active),
            meta={"plant": self.plant.name, "controller_model": c.robot.name, "control_dt_s": self.control_dt,
                  "substeps": self.substeps, "duration_s": duration, "engine": "compiled",
                  "plant_payloads_kg": [pl.mass for pl in self.plant.payloads]})


_DRIVER = r"""
#include <string.h>
#include <math.h>
int ctrl(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int ctrl_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int period(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int period_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);

#define NV @NV@
#define NR @NR@
#define NK @NK@
static casadi_int iw_c[@IWC@ + 1]; static casadi_real w_c[@WC@ + 1];
static casadi_int iw_p[@IWP@ + 1]; static casadi_real w_p[@WP@ + 1];

int uos_step(const double* q, const double* v, const double* x, const double* xd, const double* xdd,
             const double* integral, double* tau, double* integral_out, double* p, double* measure) {
  const casadi_real* arg[6] = {q, v, x, xd, xdd, integral};
  casadi_real* res[5] = {tau, integral_out, p, measure, 0};
  double err[NR];
  res[4] = err;
  return ctrl(arg, res, iw_c, w_c, 0);
}

int uos_run(int n, const double* q0, const double* v0, const double* x, const double* xd, const double* xdd,
            double* integral, double* q, double* v, double* tau, double* p, double* err, double* meas) {
  memcpy(q, q0, sizeof(double) * NV);
  memcpy(v, v0, sizeof(double) * NV);
  double integral_new[NR];
  for (int k = 0; k < n; ++k) {
    const casadi_real* arg[6] = {q + k * NV, v + k * NV, x + k * NR, xd + k * NR, xdd + k * NR, integral};
    casadi_real* res[5] = {tau + k * NR, integral_new, p + k * NK, meas + k, err + k * NR};
    if (ctrl(arg, res, iw_c, w_c, 0)) return 1;
    memcpy(integral, integral_new, sizeof(double) * NR);
    if (k + 1 < n) {
      const casadi_real* parg[3] = {q + k * NV, v + k * NV, tau + k * NR};
      casadi_real* pres[2] = {q + (k + 1) * NV, v + (k + 1) * NV};
      if (period(parg, pres, iw_p, w_p, 0)) return 2;
      for (int i = 0; i < NV; ++i) if (!isfinite(q[(k + 1) * NV + i]) || !isfinite(v[(k + 1) * NV + i])) return 3;
    }
  }
  return 0;
}
"""


_EXTENSION = r"""
#define PY_SSIZE_T_CLEAN
#include <Python.h>

static int uos_getbuf(PyObject* o, Py_buffer* b, Py_ssize_t n, int writable) {
  if (PyObject_GetBuffer(o, b, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0)) < 0) return -1;
  if (b->len != n * (Py_ssize_t)sizeof(double) || b->format == NULL || strcmp(b->format, "d") != 0) {
    PyBuffer_Release(b);
    PyErr_SetString(PyExc_ValueError, "step() takes contiguous float64 arrays of the controller's sizes");
    return -1;
  }
  return 0;
}

static PyObject* uos_py_step(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 7) {
    PyErr_SetString(PyExc_TypeError, "step(q, v, x_des, xd_des, xdd_des, integral, tau_out)");
    return NULL;
  }
  Py_buffer b[7];
  const Py_ssize_t sizes[7] = {NV, NV, NR, NR, NR, NR, NR};
  int i;
  for (i = 0; i < 7; ++i) {
    if (uos_getbuf(args[i], &b[i], sizes[i], i >= 5) < 0) {
      while (i--) PyBuffer_Release(&b[i]);
      return NULL;
    }
  }
  double integral_new[NR], p[NK], meas, err[NR];
  const casadi_real* arg[6] = {b[0].buf, b[1].buf, b[2].buf, b[3].buf, b[4].buf, b[5].buf};
  casadi_real* res[5] = {b[6].buf, integral_new, p, &meas, err};
  int rc = ctrl(arg, res, iw_c, w_c, 0);
  memcpy(b[5].buf, integral_new, sizeof(double) * NR);
  for (i = 0; i < 7; ++i) PyBuffer_Release(&b[i]);
  if (rc) {
    PyErr_SetString(PyExc_RuntimeError, "the compiled control law failed");
    return NULL;
  }
  return PyFloat_FromDouble(meas);
}

static PyMethodDef uos_methods[] = {
  {"step", (PyCFunction)(void (*)(void))uos_py_step, METH_FASTCALL, "one control step, in place"},
  {NULL, NULL, 0, NULL}};
static struct PyModuleDef uos_module = {PyModuleDef_HEAD_INIT, "@MOD@", NULL, -1, uos_methods};
PyMODINIT_FUNC PyInit_@MOD@(void) { return PyModule_Create(&uos_module); }
"""


def _build_extension(cc: str, source: str, digest: str, tmp: Path):
    """Compile the law as a CPython extension module (no ctypes overhead); None without Python headers."""
    import importlib.util
    import sysconfig

    include = sysconfig.get_paths().get("include")
    if not include or not (Path(include) / "Python.h").exists():
        return None
    name = f"uos_ext_{digest}"
    try:
        path = _build_library(cc, source + "\n" + _EXTENSION.replace("@MOD@", name), name, tmp,
                              flags=(f"-I{include}",), suffix=sysconfig.get_config_var("EXT_SUFFIX") or ".so")
    except CompiledBackendError:
        return None
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _cache_dir() -> Path:
    base = os.environ.get("UOS_CACHE_DIR") or os.path.join(os.environ.get("XDG_CACHE_HOME", str(Path.home() /
                                                                                               ".cache")), "uos")
    d = Path(base) / "compiled"
    d.mkdir(parents=True, exist_ok=True)
    return d


def _plant_period(ca, plant: Robot, dt: float, substeps: int):
    """CasADi function ``period(q, v, tau) -> (q+, v+)``: one control period of the plant under the zero-order-
    hold torque tau of its active joints, ``substeps`` classical RK4 steps (as :func:`simulate`).
    """
    nv, r = plant.nv, plant.n_active
    u = ca.SX.sym("u", r)
    qp, vp = ca.SX.sym("qp", nv), ca.SX.sym("vp", nv)
    ap = ca.SX.sym("ap", nv)
    tau_p = _rnea(ca, plant, qp, vp, ap)
    Mp = ca.jacobian(tau_p, ap)
    bp = ca.substitute(tau_p, ap, ca.SX.zeros(nv))
    u_full = ca.SX.zeros(nv)
    for j, i in enumerate([int(i) for i in plant.active_idx]):
        u_full[i] = u[j]
    fd = ca.Function("fd", [qp, vp, u], [ca.solve(Mp, u_full - bp)])
    h = dt / substeps
    qs, vs = qp, vp
    for _ in range(substeps):  # the simulator's RK4 step, on CasADi expressions
        qs, vs = rk4_step(lambda qq, vv: fd(qq, vv, u), lambda qq, dq: qq + dq, qs, vs, h)
    return ca.Function("period", [qp, vp, u], [qs, vs])


def _compiler() -> str:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise CompiledBackendError("no C compiler found (cc or gcc): install gcc to use the compiled backend")
    return cc


def _generate(ca, tmp: Path, *functions) -> str:
    cg = ca.CodeGenerator("uos_gen.c", {"with_header": False})
    for f in functions:
        cg.add(f)
    cg.generate(str(tmp) + os.sep)
    return (tmp / "uos_gen.c").read_text()


def _build_library(cc: str, source: str, name: str, tmp: Path, *, flags: Sequence[str] = (),
                   suffix: str = ".so") -> Path:
    """Compile ``source`` to the shared library ``name + suffix`` in the cache (once: the name carries its hash);
    written under a temporary name and renamed, so a concurrent or interrupted build never leaves a broken one.
    """
    lib = _cache_dir() / f"{name}{suffix}"
    if not lib.exists():
        src = tmp / f"{name}.c"
        src.write_text(source)
        part = lib.with_name(f"{name}.{os.getpid()}.tmp")
        proc = subprocess.run([cc, "-O2", "-shared", "-fPIC", *flags, "-o", str(part), str(src), "-lm"],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise CompiledBackendError(f"compiling the generated code failed: {proc.stderr[-2000:]}")
        os.replace(part, lib)
    return lib


_PLANT_DRIVER = r"""
int period(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
static casadi_int iw_p[@IWP@ + 1]; static casadi_real w_p[@WP@ + 1];
int uos_period(const double* q, const double* v, const double* tau, double* q_out, double* v_out) {
  const casadi_real* arg[3] = {q, v, tau};
  casadi_real* res[2] = {q_out, v_out};
  return period(arg, res, iw_p, w_p, 0);
}
"""


class CompiledPlant:
    """One control period of a plant (zero-order-hold torque, RK4 substeps) compiled to C; built by
    :func:`compile_plant` and used by ``simulate(..., plant_backend="compiled")``.
    """

    def __init__(self, lib_path: Path, nv: int, r: int):
        self.lib = ctypes.CDLL(str(lib_path))
        self.lib_path = lib_path
        P = ctypes.POINTER(ctypes.c_double)
        self.lib.uos_period.argtypes = [P] * 5
        self.lib.uos_period.restype = ctypes.c_int
        self._q, self._v, self._tau = np.zeros(nv), np.zeros(nv), np.zeros(r)
        self._out = np.zeros(2 * nv)
        self._q_out, self._v_out = self._out[:nv], self._out[nv:]
        self._args = [a.ctypes.data_as(P) for a in (self._q, self._v, self._tau, self._q_out, self._v_out)]
        self._call = self.lib.uos_period

    def period(self, q, v, tau) -> tuple[np.ndarray, np.ndarray] | None:
        """The state one control period later under the active torques tau (r,); None when it is not finite."""
        self._q[:] = q
        self._v[:] = v
        self._tau[:] = tau
        if self._call(*self._args) != 0:
            raise CompiledBackendError("the compiled plant failed")
        if not np.isfinite(self._out).all():
            return None
        return self._q_out.copy(), self._v_out.copy()


_PLANTS: dict[tuple, CompiledPlant] = {}
"""Compiled plants of this process, by the fingerprint of their dynamics (building the symbolic model again for
every run costs more than the run on large arms)."""


def _fingerprint(plant: Robot, control_dt: float, substeps: int) -> tuple:
    m = plant.model
    parts = [np.asarray(m.inertias[i].toDynamicParameters()) for i in range(m.njoints)]
    parts += [np.asarray(m.jointPlacements[i].homogeneous).ravel() for i in range(m.njoints)]
    parts += [np.asarray(m.armature), np.asarray(plant.damping), np.asarray(m.gravity.linear)]
    kinds = tuple(m.joints[i].shortname() for i in range(m.njoints))
    return (kinds, np.concatenate(parts).tobytes(), tuple(int(i) for i in plant.active_idx), float(control_dt),
            int(substeps))


def compile_plant(plant: Robot, control_dt: float, substeps: int = 4) -> CompiledPlant:
    """Generate, compile (once, cached on disk by a hash of the code) and load one control period of ``plant``;
    a plant with the same dynamics is reused within the process.

    Raises:
        CompiledBackendError: continuous joints, or no C compiler.
        ImportError: CasADi is not installed.
    """
    ca = _casadi()
    if plant.nq != plant.nv:
        raise CompiledBackendError("the compiled backend does not handle continuous joints (nq > nv)")
    key = _fingerprint(plant, control_dt, substeps)
    if key in _PLANTS:
        return _PLANTS[key]
    period_f = _plant_period(ca, plant, float(control_dt), int(substeps))
    cc = _compiler()
    tmp = Path(tempfile.mkdtemp(prefix="uos_cg_"))
    try:
        driver = _PLANT_DRIVER.replace("@IWP@", str(int(period_f.sz_iw()))).replace("@WP@", str(int(period_f.sz_w())))
        source = _generate(ca, tmp, period_f) + "\n" + driver
        digest = hashlib.sha256(source.encode()).hexdigest()[:16]
        lib = _build_library(cc, source, f"uos_plant_{digest}", tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    _PLANTS[key] = out = CompiledPlant(lib, plant.nv, plant.n_active)
    return out


def compile_loop(controller, plant: Robot | None = None, control_dt: float | None = None,
                 substeps: int = 4) -> CompiledLoop:
    r"""Generate, compile and load the control law of ``controller`` and the dynamics of ``plant``.

    The log of :meth:`CompiledLoop.run` matches :func:`~underactuated_os.simulation.simulate` (same hold, same
    RK4) up to floating-point round-off; its last row repeats the last command. The library is cached by a hash of
    the generated code.

    Args:
        controller: an :class:`~underactuated_os.controllers.OperationalSpaceController` on Cartesian and/or joint
            coordinates.
        plant: the simulated robot (default: the controller's model).
        control_dt: control period [s] (default: the controller's ``dt``).
        substeps: RK4 substeps per period.

    Raises:
        CompiledBackendError: unsupported joints or coordinates, or no C compiler.
        ImportError: CasADi is not installed.
    """
    ca = _casadi()
    plant = controller.robot if plant is None else plant
    model_robot = controller.robot
    if model_robot.nq != model_robot.nv or plant.nq != plant.nv:
        raise CompiledBackendError("the compiled backend does not handle continuous joints (nq > nv)")
    dt = controller.dt if control_dt is None else float(control_dt)
    nv, r = model_robot.nv, model_robot.n_active
    kp, kv, ki = (ca.SX(g) for g in (controller.pid.kp, controller.pid.kv, controller.pid.ki))
    q, v = ca.SX.sym("q", nv), ca.SX.sym("v", nv)
    x_d, xd_d, xdd_d, integ = (ca.SX.sym(n, r) for n in ("x", "xd", "xdd", "integral"))
    value, J, bias = _coordinates(ca, controller.coords, q, v)
    rows = [int(i) for i in controller.active_rows]
    a = ca.SX.sym("a", nv)
    tau_full = _rnea(ca, model_robot, q, v, a)
    M = ca.jacobian(tau_full, a)
    b = ca.substitute(tau_full, a, ca.SX.zeros(nv))
    ia, ip = [int(i) for i in model_robot.active_idx], [int(i) for i in model_robot.passive_idx]
    x = ca.vertcat(*[value[i] for i in rows])
    xdot = ca.vertcat(*[(J @ v)[i] for i in rows])
    e = x_d - x
    integ_new = integ + e * dt
    xdd_cmd = xdd_d + kv * (xd_d - xdot) + kp * e + ki * integ_new
    J_x = ca.vertcat(*[J[i, :] for i in rows])
    A = ca.vertcat(J_x, ca.vertcat(*[M[i, :] for i in ip]))
    rhs = ca.vertcat(xdd_cmd - ca.vertcat(*[bias[i] for i in rows]), -ca.vertcat(*[b[i] for i in ip]))
    qdd = ca.solve(A, rhs)
    tau = ca.vertcat(*[M[i, :] @ qdd + b[i] for i in ia])
    # singularity guard: the Hadamard ratio |det A| / prod ||rows|| (0 exactly where the law is singular)
    measure = ca.fabs(ca.det(A))
    for i in range(nv):
        measure = measure / ca.norm_2(A[i, :])
    ctrl_f = ca.Function("ctrl", [q, v, x_d, xd_d, xdd_d, integ], [tau, integ_new, value, measure, e])

    period_f = _plant_period(ca, plant, dt, substeps)

    cc = _compiler()
    tmp = Path(tempfile.mkdtemp(prefix="uos_cg_"))
    gen = _generate(ca, tmp, ctrl_f, period_f)
    sizes = {}
    for name, f in (("C", ctrl_f), ("P", period_f)):
        sizes["IW" + name] = int(f.sz_iw())
        sizes["W" + name] = int(f.sz_w())
    driver = _DRIVER
    for key, val in {"NV": nv, "NR": r, "NK": controller.coords.size, **sizes}.items():
        driver = driver.replace(f"@{key}@", str(val))
    source = gen + "\n" + driver
    digest = hashlib.sha256(source.encode()).hexdigest()[:16]
    lib = _build_library(cc, source, f"uos_{digest}", tmp)
    extension = _build_extension(cc, source, digest, tmp)
    shutil.rmtree(tmp, ignore_errors=True)
    loop = CompiledLoop(lib, controller, plant, dt, substeps)
    loop.extension = extension
    return loop

