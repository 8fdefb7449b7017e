"""From C source to loaded machine code: the C compiler, the on-disk cache of shared
libraries, and the CPython extension of the control law.

Libraries are cached under ``$UOS_CACHE_DIR/compiled`` (default ``$XDG_CACHE_HOME/uos/compiled``, else
``~/.cache/uos/compiled``), named by a hash of their source, so a given source is compiled once per machine.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ...exceptions import CompiledBackendError
from .templates import EXTENSION

__all__ = ["build_extension", "build_library", "cache_dir", "compiler"]


def cache_dir() -> Path:
    """The directory of the compiled libraries (created if needed)."""
    base = os.environ.get("UOS_CACHE_DIR") or os.path.join(os.environ.get("XDG_CACHE_HOME", str(Path.home() /
                                                                                               ".cache")), "uos")
    d = Path(base) / "compiled"
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CompiledBackendError(f"the cache of compiled code {d} cannot be created ({e}): set UOS_CACHE_DIR to a "
                                   "writable directory") from e
    return d


def _writable(d: Path) -> bool:
    return os.access(d, os.W_OK | os.X_OK)


def compiler() -> str:
    """Path of the C compiler (``cc``, else ``gcc``); :class:`CompiledBackendError` when there is none."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise CompiledBackendError("no C compiler found (cc or gcc): install gcc to use the compiled backend")
    return cc


def build_library(cc: str, source: str, name: str, tmp: Path, *, flags: Sequence[str] = (),
                  suffix: str = ".so") -> Path:
    """Compile ``source`` to the shared library ``name + suffix`` in the cache (once: the name carries its hash);
    written under a temporary name and renamed, so a concurrent or interrupted build never leaves a broken one.
    """
    lib = cache_dir() / f"{name}{suffix}"
    if not lib.exists():
        if not _writable(lib.parent):
            raise CompiledBackendError(f"the cache of compiled code {lib.parent} is not writable and does not hold "
                                       f"{lib.name} yet: set UOS_CACHE_DIR to a writable directory (or make this one "
                                       "writable)")
        src = tmp / f"{name}.c"
        src.write_text(source)
        part = lib.with_name(f"{name}.{os.getpid()}.tmp")
        proc = subprocess.run([cc, "-O3", "-shared", "-fPIC", *flags, "-o", str(part), str(src), "-lm"],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise CompiledBackendError(f"compiling the generated code failed: {proc.stderr[-2000:]}")
        os.replace(part, lib)
    return lib


def build_extension(cc: str, source: str, digest: str, tmp: Path, *, template: str = EXTENSION,
                    prefix: str = "uos_ext_"):
    """Compile ``source`` with the CPython extension ``template`` appended (default the law's, ``step``; the
    plant's is ``templates.PLANT_EXTENSION``, ``period``) as a module (no ctypes overhead); None without Python
    headers or when it does not compile.

    The module is named ``prefix`` + a hash of ``digest`` (the source's), the template and numpy's version (whose
    headers it is compiled against): a changed template or numpy is a new module, never a stale one from the cache.
    """
    import hashlib
    import importlib.util
    import sysconfig

    include = sysconfig.get_paths().get("include")
    if not include or not (Path(include) / "Python.h").exists():
        return None
    key = hashlib.sha256("\n".join((digest, template, np.__version__)).encode()).hexdigest()[:16]
    name = f"{prefix}{key}"
    try:
        path = build_library(cc, source + "\n" + template.replace("@MOD@", name), name, tmp,
                             flags=(f"-I{include}", f"-I{np.get_include()}"),
                             suffix=sysconfig.get_config_var("EXT_SUFFIX") or ".so")
    except CompiledBackendError:
        return None
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
