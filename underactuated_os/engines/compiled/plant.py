"""The compiled plant: one control period of a robot (zero-order-hold torque, RK4 substeps) in C, which
``simulate(..., engine="compiled")`` calls from the Python loop (brakes, launches, sensors and singularity
policies all still apply).
"""

from __future__ import annotations

import ctypes
import hashlib
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ...exceptions import CompiledBackendError, InvalidArgument
from ...model import Robot
from ...progress import status
from .build import build_extension, build_library, compiler
from .model_data import check_no_continuous_joints, plant_source
from .templates import PLANT_EXTENSION

__all__ = ["CompiledPlant", "compile_plant"]

_isfinite = math.isfinite


class CompiledPlant:
    """One control period of a plant (zero-order-hold torque, RK4 substeps) compiled to C; built by
    :func:`compile_plant` and used by ``simulate(..., engine="compiled")``.

    :meth:`period` calls the CPython extension of the same source (``extension.period``: the arrays' buffers
    read in place, the new state in two new arrays) when it could be built, and the library's ``uos_period``
    through ctypes (copies into and out of its buffers) for inputs that are not contiguous float64 arrays, or
    without Python headers; both run the same compiled period, so they give the same bits.
    """

    def __init__(self, lib_path: Path, nv: int, r: int, extension=None):
        self.extension = extension  # the CPython module of the same source (``period``), or None
        self._fast = None if extension is None else extension.period
        self.lib = ctypes.CDLL(str(lib_path))
        self.lib_path = lib_path
        P = ctypes.POINTER(ctypes.c_double)
        self._q, self._v, self._tau = np.zeros(nv), np.zeros(nv), np.zeros(r)
        self._out = np.zeros(2 * nv)
        self._q_out, self._v_out = self._out[:nv], self._out[nv:]
        # the period is called with its five buffers' addresses as c_void_p and no argtypes: ctypes then passes
        # them as they are (converting POINTER(c_double) arguments through argtypes costs ~1 us a call); the
        # buffers live as long as this object
        self._call = self.lib.uos_period
        self._call.restype = ctypes.c_int
        self._args = [ctypes.c_void_p(a.ctypes.data) for a in (self._q, self._v, self._tau, self._q_out, self._v_out)]
        self.lib.uos_terms.argtypes = [P] * 4
        self.lib.uos_terms.restype = None
        self.nv = nv

    def period(self, q, v, tau) -> tuple[np.ndarray, np.ndarray] | None:
        """The state one control period later under the active torques tau (r,); None when it is not finite."""
        fast = self._fast
        if fast is not None:  # the extension takes contiguous float64 arrays of the sizes, in place
            try:
                return fast(q, v, tau)
            except ValueError:  # another input: through the buffers below
                pass
        for name, x, buf in (("q", q, self._q), ("v", v, self._v), ("tau", tau, self._tau)):
            buf[:] = self._values(name, x, buf.size)
        if self._call(*self._args) != 0:
            raise CompiledBackendError("the compiled plant failed")
        # finite: checked on Python floats (a few joints), the same verdict as np.isfinite(out).all()
        if not all(map(_isfinite, self._out.tolist())):
            return None
        return self._q_out.copy(), self._v_out.copy()


    @staticmethod
    def _values(name: str, x, n: int) -> np.ndarray:
        """``x`` as n float64 numbers (any shape of n elements); :class:`InvalidArgument` for anything else (a
        wrong length would otherwise be broadcast into the buffer, None read as NaN).
        """
        try:
            a = None if x is None else np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            a = None
        if a is None or a.size != n:
            raise InvalidArgument(f"CompiledPlant.period {name}", x, f"an array of {n} numbers",
                                  f"Pass {name} with shape ({n},).")
        return a.reshape(n)

    def terms(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        """The plant's joint-space inertia M (nv, nv) (armature included) and b(q, v) (nv,) (gravity, Coriolis and
        centrifugal terms and viscous friction) as the compiled kernel computes them: ``M qdd + b = u``.
        """
        P = ctypes.POINTER(ctypes.c_double)
        q, v = (np.ascontiguousarray(x, dtype=float).reshape(self.nv) for x in (q, v))
        M, b = np.zeros((self.nv, self.nv)), np.zeros(self.nv)
        self.lib.uos_terms(*(a.ctypes.data_as(P) for a in (q, v, M, b)))
        return M, b


_PLANTS: dict[tuple[str, float, int], CompiledPlant] = {}
"""Compiled plants of this process, by ``(plant.fingerprint(), control_dt, substeps)`` (the source is
not generated and hashed again for every run)."""


def compile_plant(plant: Robot, control_dt: float, substeps: int = 4) -> CompiledPlant:
    """Generate, compile (once, cached on disk by a hash of the code) and load one control period of ``plant``;
    a plant with the same dynamics (the same :meth:`~underactuated_os.model.Robot.fingerprint`) is reused within
    the process.

    Raises:
        CompiledBackendError: continuous joints, or no C compiler.
    """
    check_no_continuous_joints(plant)
    key = (plant.fingerprint(), float(control_dt), int(substeps))
    if key in _PLANTS:
        return _PLANTS[key]
    source = plant_source(plant, float(control_dt), int(substeps))
    cc = compiler()
    tmp = Path(tempfile.mkdtemp(prefix="uos_cg_"))
    try:
        digest = hashlib.sha256(source.encode()).hexdigest()[:16]
        with status(f"compiling the plant of {plant.name} to C ({Path(cc).name}; cached on disk after the first "
                    "time) ..."):
            # one compilation: the extension module (``period`` called from Python without ctypes) also exports
            # uos_period / uos_terms for ctypes; a plain library only where it cannot be built (no Python headers)
            extension = build_extension(cc, source, digest, tmp, template=PLANT_EXTENSION, prefix="uos_plant_ext_")
            lib = (Path(extension.__file__) if extension is not None
                   else build_library(cc, source, f"uos_plant_{digest}", tmp))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    _PLANTS[key] = out = CompiledPlant(lib, plant.nv, plant.n_active, extension)
    return out
