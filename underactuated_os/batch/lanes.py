"""The plants' stage for several plants at once (the lanes of :mod:`.kernel_lanes`): the tape's LLVM IR on
``<LANES x double>`` vectors (:meth:`~.symbolic.TapedPlants.vector_source`), compiled by numba's own code generator
(the host CPU's features and numba's optimisation passes, as the scalar ``cfunc`` of :mod:`.compiled`), so that one
call evaluates the stage of :data:`LANES` plants on the CPU's SIMD units, each lane bit for bit the scalar stage.

The machine code is cached beside the generated modules of :mod:`.compiled`, named by the hash of the IR, of
numba's code generator (target, CPU, features) and numba's version: the first process compiles (some 0.5 to 1 s
on a 6-DOF arm), later ones load it.
"""

from __future__ import annotations

import hashlib
import pickle
from pathlib import Path

import llvmlite.binding as llvm
import numba
from numba.core.compiler_lock import global_compiler_lock
from numba.core.registry import cpu_target

from ..io import atomic_path
from .symbolic import TapedPlants

__all__ = ["LANES", "lanes_stage"]

LANES = 8 if llvm.get_host_cpu_features().get("avx512f", False) else 4
"""Plants per vector call: 8 with AVX-512 (one zmm register per value), else 4 (one ymm register with AVX2; two
xmm registers on older CPUs, still correct)."""

_NAME = "plant_lanes"
_LIBRARIES: dict[str, object] = {}  # the compiled libraries of this process, by key (they must outlive the calls)
_BY_TAPE: dict[tuple[int, int], tuple] = {}  # (tape, address) by the tape's id and the lanes


def lanes_stage(plants: TapedPlants, cache_dir: Path, lanes: int = LANES) -> int:
    """The address of the compiled ``void uos_lanes_<hash>(const double *z, double *out)`` of ``plants``' arm for
    ``lanes`` plants (inputs and outputs lane-interleaved, see :meth:`~.tape.Tape.vector_ir`).
    """
    memo = _BY_TAPE.get((id(plants.tape), lanes))
    if memo is not None and memo[0] is plants.tape:
        return memo[1]  # the same tape (recorded once per arm): no IR generated again
    codegen = cpu_target.target_context.codegen()
    text = plants.vector_source(_NAME, lanes)
    key = hashlib.sha256((text + repr((codegen.magic_tuple(), numba.__version__))).encode()).hexdigest()[:24]
    name = f"uos_lanes_{key}"  # one symbol per library: numba's engine finds functions by name
    lib = _LIBRARIES.get(key)
    if lib is None:
        with global_compiler_lock:
            lib = _load(codegen, cache_dir / f"{name}.pkl")
            if lib is None:
                lib = _compile(codegen, plants.vector_source(name, lanes), name)
                with atomic_path(cache_dir / f"{name}.pkl") as tmp:
                    tmp.write_bytes(pickle.dumps(lib.serialize_using_object_code()))
        _LIBRARIES[key] = lib
    address = lib.get_pointer_to_function(name)
    _BY_TAPE[(id(plants.tape), lanes)] = (plants.tape, address)
    return address


def _compile(codegen, text: str, name: str):
    lib = codegen.create_library(name)
    lib.enable_object_caching()  # its machine code kept for serialize_using_object_code
    module = llvm.parse_assembly(text)
    module.triple = llvm.get_process_triple()
    module.data_layout = str(codegen.target_data)
    module.verify()
    lib.add_llvm_module(module)
    lib.finalize()
    return lib


def _load(codegen, path: Path):
    """The library cached at path, or None (absent, or unreadable: compiled again)."""
    if not path.exists():
        return None
    try:
        return codegen.unserialize_library(pickle.loads(path.read_bytes()))  # noqa: S301 - our own cache file
    except Exception:  # noqa: BLE001 - a stale or truncated cache entry is compiled again
        return None
