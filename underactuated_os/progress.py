"""Progress lines on the terminal: a bar for work in steps (experiments, a campaign's chunks), a spinner for a wait.

Drawn with ``rich`` on stderr, so that what a command prints on stdout (its results) stays clean for a pipe or a
file. They are shown only when stderr is a terminal and the user has not asked for quiet (:func:`set_quiet`,
``--quiet`` on the command line, or the environment variable ``UOS_QUIET=1``); otherwise every call here does
nothing, so library code may call them freely. Nothing is drawn after a bar closes (``transient``): the lines a
command prints itself are what remains.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from typing import IO

__all__ = ["ProgressBar", "progress_bar", "progress_enabled", "set_quiet", "status"]

_QUIET = False


def set_quiet(quiet: bool = True) -> None:
    """Turn every progress line of this process off (``quiet=True``) or back on (when stderr is a terminal)."""
    global _QUIET
    _QUIET = bool(quiet)


def progress_enabled(stream: IO | None = None) -> bool:
    """Whether progress lines are drawn on ``stream`` (default stderr): a terminal, and not quiet."""
    if _QUIET or os.environ.get("UOS_QUIET", "").strip() not in ("", "0"):
        return False
    return _isatty(sys.stderr if stream is None else stream)


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # a closed or file-like stream without a terminal
        return False


class ProgressBar:
    """A bar of ``total`` steps (from :func:`progress_bar`); :meth:`advance` moves it and names the next step."""

    def __init__(self, progress=None, task=None):
        self._progress, self._task = progress, task

    @property
    def shown(self) -> bool:
        """Whether the bar is drawn (a terminal, not quiet)."""
        return self._progress is not None

    def advance(self, steps: int = 1, description: str | None = None) -> None:
        """One (or ``steps``) more steps done; ``description`` replaces the text before the bar."""
        if self._progress is None:
            return
        if description is None:
            self._progress.advance(self._task, steps)
        else:
            self._progress.update(self._task, advance=steps, description=description)

    def update(self, completed: int, total: int | None = None) -> None:
        """Set the steps done (and the total, when it became known only now)."""
        if self._progress is not None:
            self._progress.update(self._task, completed=completed, **({} if total is None else {"total": total}))

    def describe(self, description: str) -> None:
        """Replace the text before the bar (what is being done now)."""
        if self._progress is not None:
            self._progress.update(self._task, description=description)

    def print(self, text: str) -> None:
        """Print a line on stdout; on a terminal, above the bar (which is redrawn below it)."""
        if self._progress is None or not _isatty(sys.stdout):
            print(text)
        else:  # stdout and the bar share the terminal: through rich, so that the bar is not overwritten
            self._progress.console.print(text, markup=False, highlight=False, soft_wrap=True)


@contextlib.contextmanager
def progress_bar(total: int, description: str) -> Iterator[ProgressBar]:
    """A progress bar of ``total`` steps on stderr with the elapsed time, while the block runs (nothing when
    :func:`progress_enabled` is False).
    """
    if not progress_enabled():
        yield ProgressBar()
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(file=sys.stderr)
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=console, transient=True, redirect_stdout=False, redirect_stderr=False) as progress:
        task = progress.add_task(description, total=total)
        yield ProgressBar(progress, task)


@contextlib.contextmanager
def status(message: str) -> Iterator[None]:
    """A spinner with ``message`` on stderr while the block runs (a long wait with no steps, such as a compile)."""
    if not progress_enabled():
        yield
        return
    from rich.console import Console

    with Console(file=sys.stderr).status(message):
        yield
