"""The ``uos`` command line: the parser of every subcommand (one module each) and the error handling."""

from __future__ import annotations

import argparse
import os
import re
import sys

from ..exceptions import UnderactuatedError
from .advise import add_advise_command
from .arms import add_arms_command
from .bench import add_bench_command
from .common import forget_created_dirs, remove_created_dirs
from .info import add_info_commands
from .loop import add_loop_command
from .models import add_models_command
from .opcount import add_opcount_command
from .reproduce import add_reproduce_command
from .robustness import add_robustness_command
from .simulate import add_simulate_command
from .view import add_view_command
from .virtual_arm import add_virtual_arm_command

__all__ = ["build_parser", "main"]

_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
"""What argparse takes for a negative number rather than an option: -3, -0.5, -.5, -2., -1e3, -9.81E+0."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, as every other error of ``uos`` (exit 2), and that reads
    a negative number in exponent form (``--gravity 0 0 -1e3``) as a number, not as an option.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"uos: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``uos`` (its subcommands' parsers are of the same class)."""
    p = _Parser(
        prog="uos",
        description="underactuated_os: operational-space control of arms with passive joints "
                    "(Arai, Tanie & Tachi 1993).",
    )
    p.add_argument("--debug", action="store_true", help="show the full traceback of an error")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)
    add_info_commands(sub)
    add_reproduce_command(sub)
    add_simulate_command(sub)
    add_advise_command(sub)
    add_arms_command(sub)
    add_bench_command(sub)
    add_models_command(sub)
    add_opcount_command(sub)
    add_robustness_command(sub)
    add_view_command(sub)
    add_loop_command(sub)
    add_virtual_arm_command(sub)
    return p


EXIT_USAGE = 2
"""Exit code of a usage error: bad input (an argument, a robot name, a model file, a path), refused before or while
the run starts."""
EXIT_FAILURE = 1
"""Exit code of a run that failed (a singularity, a diverging simulation, a campaign error, an I/O error)."""
EXIT_BROKEN_PIPE = 141
"""Exit code when the reader of the output went away (``uos info ... | head -1``): 128 + SIGPIPE, as a shell does."""


def _one_line(e: BaseException) -> str:
    text = " ".join(str(e).split()) or type(e).__name__
    return text if len(text) <= 2000 else text[:1997] + "..."


def _error_exit(e: BaseException) -> int:
    """The one-line message of an error on stderr, and its exit code."""
    if isinstance(e, UnderactuatedError):
        usage = isinstance(e, ValueError | LookupError | TypeError)
        print(f"uos: error: {_one_line(e)}", file=sys.stderr)
        return EXIT_USAGE if usage else EXIT_FAILURE
    if isinstance(e, OSError):
        where = f" ({e.filename})" if getattr(e, "filename", None) else ""
        print(f"uos: error: {e.strerror or _one_line(e)}{where}", file=sys.stderr)
        return EXIT_FAILURE
    if isinstance(e, MemoryError):
        print("uos: error: out of memory; ask for a smaller run (shorter --duration, fewer runs)", file=sys.stderr)
        return EXIT_FAILURE
    print(f"uos: error: {type(e).__name__}: {_one_line(e)} (an unexpected error: run `uos --debug ...` for the "
          "traceback and report it)", file=sys.stderr)
    return EXIT_FAILURE


def _quiet_stdout() -> None:
    """Point stdout at /dev/null once its reader has gone, so that the interpreter's last flush is silent."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # pragma: no cover - no stdout file descriptor
        pass


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``uos`` and ``python -m underactuated_os``.

    Bad input never ends in a traceback: a typed error's message (it names the field, the value and the fix), or
    an I/O error's, is printed on one line; the exit code is :data:`EXIT_USAGE` for bad input and
    :data:`EXIT_FAILURE` for a failed run. ``--debug`` shows the traceback instead.
    """
    args = build_parser().parse_args(argv)
    forget_created_dirs()  # an earlier command's directories (same process) are not this one's to remove
    try:
        code = args.func(args)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE
    except KeyboardInterrupt:
        if args.debug:
            raise
        print("uos: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # every error: one line (the typed ones carry their fix)
        if args.debug:
            raise
        remove_created_dirs()  # the output directories this run created and left empty
        try:
            return _error_exit(e)
        except BrokenPipeError:  # pragma: no cover - stderr gone too
            return EXIT_FAILURE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
