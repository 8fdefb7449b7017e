"""``uos opcount``: the operation counts of the torque computation against the paper's, as a table, a Markdown
document (``docs/opcount.md``) and a plot (:mod:`underactuated_os.studies.opcount`).
"""

from __future__ import annotations

import argparse
import sys
from functools import partial

__all__ = ["add_opcount_command"]


def add_opcount_command(subparsers) -> argparse.ArgumentParser:
    """Register ``uos opcount [--table] [--plot PATH] [--markdown PATH] [--n-max N]`` on an argparse subparsers
    object (it sets ``func``, which returns an exit code); return its parser. Without an option it prints the table.
    """
    p = subparsers.add_parser(
        "opcount", help="operation counts of the torque computation against the paper's (table, Markdown, plot)",
        description="Operation counts of the torque computation against the paper's.")
    p.add_argument("--table", action="store_true", help="print the Markdown table")
    p.add_argument("--plot", metavar="PATH", help="write the plot (PNG)")
    p.add_argument("--markdown", metavar="PATH", help="write the Markdown document (heading + table)")
    p.add_argument("--n-max", type=int, default=12, help="largest number of joints (default 12)")
    p.set_defaults(func=partial(_cmd_opcount, parser=p))
    return p


def _cmd_opcount(args, parser: argparse.ArgumentParser) -> int:
    from ..io import atomic_write_text
    from ..studies.opcount import format_table, markdown_document, plot_counts, table
    from .common import output_file

    if args.n_max < 2:
        parser.error("--n-max must be at least 2")
    for option, path in (("--plot", args.plot), ("--markdown", args.markdown)):
        if path:
            output_file(path, option)
    rows = table(args.n_max)
    if args.table or not (args.plot or args.markdown):
        sys.stdout.write(format_table(rows))
    if args.plot:
        plot_counts(args.plot, args.n_max)
    if args.markdown:
        atomic_write_text(args.markdown, markdown_document(rows))
    return 0
