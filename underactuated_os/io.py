"""Atomic file output: a result is either wholly written or not there at all; the temporaries of killed writers go.

:func:`atomic_path` writes beside the target, in a temporary named ``.NAME.PID.XXXXXXXX.tmp`` (the target's name,
the writer's process id, eight random characters), then renames it onto the target. A writer killed by SIGKILL
cannot remove its temporary; the next write of the same target removes it (and any other stale temporary of that
target), and :func:`remove_stale_temporaries` removes every stale temporary of a folder (``uos reproduce`` and a
campaign's results directory call it when they start).

A temporary is stale when its name has exactly that pattern and its writer is gone: the PID in its name is no running
process of this machine (a zombie counts as gone), or, for the names without a PID that earlier versions wrote
(``.NAME.XXXXXXXX.tmp``), it is older than :data:`STALE_AGE_S`. Nothing else is ever removed. The PID is looked up
on this machine only: a folder shared with another machine that writes into it at the same time is not supported.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

__all__ = ["STALE_AGE_S", "atomic_path", "atomic_write_text", "remove_stale_temporaries", "save_figure",
           "stale_temporaries"]

STALE_AGE_S = 60.0
"""Age [s] past which a temporary without a writer PID in its name (the earlier name) counts as stale."""

_TAG = r"[a-z0-9_]{8}"  # tempfile's random part
_WITH_PID = re.compile(rf"^\.(?P<name>.+)\.(?P<pid>[0-9]+)\.{_TAG}\.tmp$")
_WITHOUT_PID = re.compile(rf"^\.(?P<name>.+)\.{_TAG}\.tmp$")


def _pid_alive(pid: int) -> bool:
    """Whether ``pid`` is a running process of this machine (not a zombie)."""
    if pid <= 0:
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    except OSError:  # pragma: no cover - unexpected: keep the file
        return True
    if sys.platform.startswith("linux"):
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            return True
        return stat[stat.rfind(")") + 2:][:1] != "Z"
    return True


def _is_stale(entry: os.DirEntry, name: str | None, now: float) -> bool:
    """Whether a directory entry is a stale temporary (of target ``name``, or of any target when None)."""
    m = _WITH_PID.match(entry.name)
    if m is not None and (name is None or m["name"] == name):
        return not _pid_alive(int(m["pid"]))
    m = _WITHOUT_PID.match(entry.name)
    if m is None or (name is not None and m["name"] != name):
        return False
    try:
        return now - entry.stat(follow_symlinks=False).st_mtime > STALE_AGE_S
    except OSError:
        return False


def stale_temporaries(directory: str | os.PathLike, name: str | None = None) -> list[Path]:
    """The stale temporaries of :func:`atomic_path` in ``directory`` (of the target ``name`` only, if given).

    Only regular files (not symbolic links, not directories) whose names match the pattern are considered.
    """
    now = time.time()
    out = []
    try:
        entries = list(os.scandir(directory))
    except OSError:  # a folder that does not exist (yet) has none
        return []
    for entry in entries:
        if not entry.name.endswith(".tmp") or not entry.name.startswith("."):
            continue
        try:
            if not entry.is_file(follow_symlinks=False):
                continue
        except OSError:
            continue
        if _is_stale(entry, name, now):
            out.append(Path(entry.path))
    return sorted(out)


def remove_stale_temporaries(directory: str | os.PathLike, name: str | None = None) -> list[Path]:
    """Remove the stale temporaries of ``directory`` (see :func:`stale_temporaries`); return those removed."""
    removed = []
    for p in stale_temporaries(directory, name):
        with contextlib.suppress(FileNotFoundError):  # another process removed it first
            p.unlink()
            removed.append(p)
    return removed


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, clean_stale: bool = True) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it is renamed onto ``path`` (atomic on POSIX).

    If the body raises, ``path`` keeps its previous content and the temporary is removed; if the process dies, the
    temporary stays until the next write of ``path`` (``clean_stale=True``) or :func:`remove_stale_temporaries`.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if clean_stale:
        remove_stale_temporaries(path.parent, path.name)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        with open(tmp_path, "rb+") as f:
            os.fsync(f.fileno())
        os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600 files; give the usual permissions
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | os.PathLike, text: str, *, clean_stale: bool = True) -> Path:
    """Write a text file atomically (see :func:`atomic_path`)."""
    with atomic_path(path, clean_stale=clean_stale) as tmp:
        tmp.write_text(text)
    return Path(path)


def save_figure(fig, path: str | os.PathLike, **kwargs) -> Path:
    """Save a matplotlib figure atomically (the format is taken from ``path``'s suffix)."""
    path = Path(path)
    fmt = path.suffix.lstrip(".") or "png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, **kwargs)
    return path
