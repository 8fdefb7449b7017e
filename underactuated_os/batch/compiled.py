"""The batch's whole run compiled (``simulate_batch(..., jit=True)``, the optional ``batch-jit`` extra): the Python
side prepares the inputs, one numba function runs every plant's loop, and the logs are wrapped as the numpy path's.

The loop (:mod:`.kernel_lanes`: the plants in lockstep lanes, the plants' stage one vector call for :data:`.lanes.LANES`
plants, :mod:`.lanes`; or :mod:`.kernel_loop`, one plant after the other, when ``lanes.LANES`` is 1: the same bits)
is compiled once per machine (numba's cache beside it). Per arm and controller
model, a module of two numba ``cfunc`` is generated: the arm's scalar functions recorded on tapes
(:meth:`~.symbolic.TapedPlants.scalar_source`, the plants' parameters as inputs;
:meth:`~.symbolic.TapedModel.scalar_source`, the nominal model folded in), which the loop calls by address. It is
written once under the user's cache directory (``~/.cache/underactuated_os/batch``, or the temporary directory
when that is not writable), named by the hash of its text, and compiled with ``cache=True``: the first process
compiles, later ones load the machine code from numba's cache next to it.

Before the loop: each distinct reference is evaluated on the run's time grid, the sensors' noise is drawn
(:class:`~.sensing.BatchSensors`), the limits and the stiffness state of every plant are gathered. After it: the
joint-limit monitors replay the logged states (the rows where a limit is crossed), and the plants that left the
batch (a reason code of :mod:`.kernel_loop`) go to ``simulate``.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from ..exceptions import BatchUnsupported
from ..io import atomic_write_text
from ..simulation.limits import LimitMonitor
from .law import BatchLaw
from .logs import plant_log
from .sensing import BatchSensors
from .symbolic import TapedPlants

__all__ = ["cache_dir", "kernel_module", "require_numba", "run_group_compiled"]

_MODULES: dict[str, object] = {}  # the generated modules loaded in this process, by their text's hash
_BY_TAPES: dict[tuple[int, int], tuple] = {}  # (plants' tape, model's tape, module) by the tapes' ids
_MARGIN = 1e-9  # the law's threshold margin (law.py)
_ENERGY_REL, _ENERGY_ABS, _GUARD_MARGIN, _SCREEN_MARGIN = 0.05, 1e-10, 1e-12, 1e-3  # as simulate.py


def require_numba() -> None:
    """BatchUnsupported naming the extra when numba is not installed."""
    if importlib.util.find_spec("numba") is None:
        raise BatchUnsupported("jit", True, "numba installed (the batch-jit extra)",
                               "pip install 'underactuated_os[batch-jit]', or pass jit=False.")


def cache_dir() -> Path:
    """Where the generated modules go: the user's cache (``$XDG_CACHE_HOME`` or ``~/.cache``, then
    ``underactuated_os/batch``), else the temporary directory; numba's cache of each goes beside it.
    """
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    for base in (Path(root), Path(tempfile.gettempdir())):
        out = base / "underactuated_os" / "batch"
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(out, os.W_OK):
            return out
    raise OSError("no writable cache directory for the batch's generated modules (set XDG_CACHE_HOME)")


def kernel_module(plants: TapedPlants, law: BatchLaw):
    """The generated module of this arm and controller model (see the module doc), loaded once per process: its
    ``plant_stage`` and ``model_terms`` are numba ``cfunc`` objects (``.address`` for :mod:`.kernel_loop`).
    """
    memo = _BY_TAPES.get((id(plants.tape), id(law.model.tape)))
    if memo is not None and memo[0] is plants.tape and memo[1] is law.model.tape:
        return memo[2]  # the same tapes (recorded once per arm and model): no source generated again
    head = "import math\n\nimport numba\n\nfrom underactuated_os.batch.kernel_loop import SIGNATURE\n\n"
    deco = '@numba.cfunc(SIGNATURE, cache=True, error_model="numpy", fastmath={"contract"})\n'
    text = (f"{head}\n{deco}" + plants.scalar_source("plant_stage") + f"\n\n{deco}"
            + law.model.scalar_source("model_terms"))
    key = hashlib.sha256(text.encode()).hexdigest()[:24]
    module = _MODULES.get(key)
    if module is not None:
        _BY_TAPES[(id(plants.tape), id(law.model.tape))] = (plants.tape, law.model.tape, module)
        return module
    path = cache_dir() / f"uos_batch_{key}.py"
    if not path.exists() or path.read_text() != text:  # an unchanged file keeps numba's cache valid
        atomic_write_text(path, text)
    name = f"uos_batch_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # numba's cache finds the module by its name when it loads the machine code
    spec.loader.exec_module(module)
    _MODULES[key] = module
    _BY_TAPES[(id(plants.tape), id(law.model.tape))] = (plants.tape, law.model.tape, module)
    return module


def _references(runs, idx, rows: int, dt: float, r: int):
    """(REF (n_refs, rows, 3, r): x_d, xd_d, xdd_d of each distinct reference on the time grid, ref_of (G,))."""
    tables, ref_of, seen = [], np.empty(len(idx), dtype=np.int64), {}
    for k, i in enumerate(idx):
        ref = runs[i]["sup"].reference
        if id(ref) not in seen:
            seen[id(ref)] = len(tables)
            table = np.empty((rows, 3, r))
            for row in range(rows):
                for c, a in enumerate(ref(row * dt)):
                    table[row, c] = np.asarray(a, dtype=float).reshape(-1)
            tables.append(table)
        ref_of[k] = seen[id(ref)]
    return np.ascontiguousarray(np.stack(tables)), ref_of


def run_group_compiled(plants, runs, steps, idx, m: int, law: BatchLaw, sensors, n_steps: int, dt: float,
                       result, meta0: dict) -> None:
    """The plants ``idx`` (all with ``m`` substeps) run by the compiled loop; their logs, or reruns, into result."""
    G = len(idx)
    group = [plants[i] for i in idx]
    from . import kernel_loop, lanes  # numba: only here (simulate_batch checked that it is installed)

    dyn = TapedPlants(group)
    module = kernel_module(dyn, law)
    ref_plant = group[0]
    n, r = ref_plant.nv, ref_plant.n_active
    rows = n_steps + 1
    ctrl, s0 = law.ctrl, steps[idx[0]]
    REF, ref_of = _references(runs, idx, rows, dt, r)
    sensing = BatchSensors([sensors[i] for i in idx], group, dt, rows)
    limit = np.array([np.full(r, np.inf) if runs[i]["limit"] is None else runs[i]["limit"] for i in idx], dtype=float)
    has_limit = np.array([runs[i]["limit"] is not None for i in idx])
    comp = np.zeros((2, law.k), dtype=np.int64)
    for c, a in law.cart:
        comp[:, c] = (0, a)
    for c, iv in law.joint:
        comp[:, c] = (1, iv)
    ints = np.array([r, n - r, law.k, law.has_frame, law.row_scale is not None, s0.recheck_periods, m, n_steps],
                    dtype=np.int64)
    floats = np.array([ctrl.singularity_threshold, ctrl.kinematic_threshold, _MARGIN, _ENERGY_REL, _ENERGY_ABS,
                       _GUARD_MARGIN, _SCREEN_MARGIN, s0.h_lambda_max, s0.recheck_rad])
    gains = np.array([np.broadcast_to(g, (r,)) for g in (law.kp, law.kv, law.ki)], dtype=float)
    row_scale = np.ones(r) if law.row_scale is None else np.asarray(law.row_scale, dtype=float)
    out = {"q": np.zeros((G, rows, n)), "v": np.zeros((G, rows, n)), "tau": np.zeros((G, rows, r)),
           "p": np.zeros((G, rows, law.k)), "error": np.zeros((G, rows, r)), "measure": np.zeros((G, rows)),
           "saturated": np.zeros((G, rows), dtype=np.bool_)}
    reason = np.zeros(G, dtype=np.int64)
    q0 = np.array([runs[i]["q"] for i in idx], dtype=float)
    v0 = np.array([runs[i]["v"] for i in idx], dtype=float)
    rate = np.array([steps[i].rate_max_1_s for i in idx], dtype=float)
    step_q = np.where(np.isfinite(sensing.step), sensing.step, 1.0)
    args = (q0, v0, dyn.param_rows, dt / m, dt, REF, ref_of, sensing.pos, sensing.vel, step_q, sensing.noisy,
            sensing.quantized, limit, has_limit, rate, ints, floats, gains, comp,
            np.asarray(law.active, dtype=np.int64), np.asarray(law.passive, dtype=np.int64),
            np.asarray(law.rows, dtype=np.int64), row_scale,
            law.model.n_outputs, out["q"], out["v"], out["tau"], out["p"], out["error"], out["measure"],
            out["saturated"], reason)
    n_lanes = lanes.LANES  # read at the call: 1 runs the plants one by one (kernel_loop), the same bits
    if n_lanes > 1:
        from . import kernel_lanes

        address = lanes.lanes_stage(dyn, cache_dir(), n_lanes)
        kernel_lanes.run_batch_lanes(module.plant_stage.address, address, n_lanes, module.model_terms.address, *args)
    else:
        kernel_loop.run_batch(module.plant_stage.address, module.model_terms.address, *args)
    monitors = [LimitMonitor(plants[i]) for i in idx]
    crossed = _limit_rows(monitors, out["q"], out["v"])
    for k, i in enumerate(idx):
        if reason[k] != kernel_loop.C_OK:
            result.rerun[i] = kernel_loop.REASONS[int(reason[k])]
            continue
        for row in np.flatnonzero(crossed[k]):  # the monitor's checks of the rows where a limit is crossed
            monitors[k].check(row * dt, out["q"][k, row], out["v"][k, row])
        steps[i].period = n_steps
        table = REF[ref_of[k]]  # shared by the plants of one reference: each log gets its own copy
        result.logs[i] = plant_log(plants[i], runs[i], steps[i], monitors[k], dt, meta0, {
            **{name: arr[k] for name, arr in out.items()}, "x_des": table[:, 0].copy(), "xd_des": table[:, 1].copy()})


def _limit_rows(monitors: list[LimitMonitor], q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(G, rows): where plant k's state crosses a velocity or position limit its monitor watches (the other rows
    report nothing), for all plants at once (:func:`.kernel_loop.limit_rows`).
    """
    from . import kernel_loop

    G, _, n = v.shape
    v_lim = np.array([mon.v_limit for mon in monitors], dtype=float).reshape(G, n)
    lo, hi = np.full((G, q.shape[2]), -np.inf), np.full((G, q.shape[2]), np.inf)
    for k, mon in enumerate(monitors):
        lo[k, mon.idx_q], hi[k, mon.idx_q] = mon.lower, mon.upper
    flag = np.zeros(q.shape[:2], dtype=np.bool_)
    kernel_loop.limit_rows(q, v, v_lim, lo, hi, np.array([mon.active for mon in monitors], dtype=np.bool_), flag)
    return flag
