"""Worker processes that die with their parent: the campaign's process pool and what each worker does first.

A :class:`~concurrent.futures.ProcessPoolExecutor`'s workers outlive a parent killed by SIGKILL (they are
re-parented and keep the parent's stdout open, so a script reading it waits forever). :func:`process_pool` builds
the pool with :func:`die_with_parent` as every worker's initializer, which

- on Linux asks the kernel for SIGKILL when the parent dies (``prctl(PR_SET_PDEATHSIG)``, through ctypes), and
- everywhere starts a daemon thread that polls ``os.getppid()`` every :data:`WATCH_INTERVAL_S` and ends the worker
  when its parent changes (re-parenting is how the death of the parent shows on POSIX).

The parent's PID is taken in the worker at start (``os.getppid()``), so the forkserver and spawn start methods work
too (their worker's parent is whichever process started it); the pool's creator is watched as well (its PID is the
initializer's argument), so a creator that died before the initializer ran is noticed at once.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import os
import signal
import sys
import threading

__all__ = ["WATCH_INTERVAL_S", "die_with_parent", "process_pool"]

WATCH_INTERVAL_S = 0.5
"""How often a worker's watchdog looks at its parent [s]."""
_PR_SET_PDEATHSIG = 1


def _set_parent_death_signal() -> bool:
    """Linux: ask for SIGKILL when the parent (the thread that forked us) exits. Returns whether it was set."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):  # no libc symbol: the watchdog alone
        return False


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process: alive
        return True
    return True


def _watch(parent: int, creator: int | None, interval_s: float) -> None:
    event = threading.Event()
    while not event.wait(interval_s):
        if os.getppid() != parent or (creator is not None and not _alive(creator)):
            os._exit(1)


def die_with_parent(creator_pid: int | None = None, interval_s: float = WATCH_INTERVAL_S) -> None:
    """Make this process end when its parent dies (a pool initializer; call it first thing in the child).

    Sets the parent-death signal where the platform has one, then watches from a daemon thread the parent (a change
    of ``os.getppid()``) and, when given, the process that created the pool, ``creator_pid``: with the fork start
    method that is the parent itself, with forkserver the process the forkserver works for. A creator already gone
    when this runs (it died before the parent-death signal was set) ends the process at once.
    """
    parent = os.getppid()
    _set_parent_death_signal()
    if creator_pid is not None and not _alive(creator_pid):
        os._exit(1)
    if parent == 1 and creator_pid is None:  # orphaned already, or started by init: nothing to watch
        return
    with contextlib.suppress(RuntimeError):  # interpreter shutting down
        threading.Thread(target=_watch, args=(parent, creator_pid, float(interval_s)), name="uos-parent-watch",
                         daemon=True).start()


def process_pool(max_workers: int | None = None, *, mp_context=None,
                 max_tasks_per_child: int | None = None) -> cf.ProcessPoolExecutor:
    """A :class:`~concurrent.futures.ProcessPoolExecutor` whose workers die with this process, SIGKILL included.

    On Linux the parent-death signal fires when the *thread* that started a worker exits: create and use the pool
    from one thread that lives as long as the pool (the main thread, or the thread running the campaign).

    Args:
        max_workers: worker processes (default: one per CPU).
        mp_context, max_tasks_per_child: as for ``ProcessPoolExecutor``.
    """
    kwargs = {} if max_tasks_per_child is None else {"max_tasks_per_child": max_tasks_per_child}
    return cf.ProcessPoolExecutor(max_workers=max_workers, mp_context=mp_context, initializer=die_with_parent,
                                  initargs=(os.getpid(),), **kwargs)
