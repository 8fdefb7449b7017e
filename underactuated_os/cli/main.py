"""The ``uos`` command line: the parser of every subcommand (one module each) and the error handling."""

from __future__ import annotations

import argparse
import sys

from ..exceptions import UnderactuatedError
from .advise import add_advise_command
from .arms import add_arms_command
from .bench import add_bench_command
from .info import add_info_commands
from .models import add_models_command
from .opcount import add_opcount_command
from .reproduce import add_reproduce_command
from .robustness import add_robustness_command
from .simulate import add_simulate_command
from .view import add_view_command

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``uos``."""
    p = argparse.ArgumentParser(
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
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``uos`` and ``python -m underactuated_os``."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (UnderactuatedError, ValueError) as e:  # our checks raise these with the fix in the message
        if args.debug:
            raise
        print(f"uos: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
