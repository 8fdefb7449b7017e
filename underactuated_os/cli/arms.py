"""``uos arms``: the acceptance table, every arm with each revolute joint passive in turn, on its defaults."""

from __future__ import annotations

import sys
import time

from .common import positive, positive_int

__all__ = ["add_arms_command"]


def _cmd_arms(args) -> int:
    from ..io import atomic_write_text
    from ..studies.acceptance import run_sweep, summary_line, sweep_arms, sweep_markdown, sweep_targets

    if not args.all and not args.arm:
        print("uos: error: name the arms with --arm NAME ... or run them all with --all", file=sys.stderr)
        return 2
    arms = sweep_arms() if args.all else []
    arms += [a for a in args.arm or [] if a not in arms]
    targets = sweep_targets(arms)
    print(f"{len(targets)} rows ({len(arms)} arms), {args.jobs} job(s), at most {args.timeout:g} s each")
    t0 = time.perf_counter()

    def progress(r):
        print(f"  {r.arm:<28} {r.passive:<30} {r.outcome:<18} {r.wall_s:6.1f} s  "
              f"{r.error_class + ': ' + r.message if r.error_class or r.message else ''}"[:200], flush=True)

    rows = run_sweep(targets, jobs=args.jobs, duration_s=args.duration, timeout_s=args.timeout, progress=progress)
    wall = time.perf_counter() - t0
    print(f"{summary_line(rows)} ({wall:.0f} s)")
    if args.out:
        path = atomic_write_text(args.out, sweep_markdown(rows, duration_s=args.duration, timeout_s=args.timeout,
                                                          wall_s=wall))
        print(f"wrote {path}")
    return 0 if all(r.ok for r in rows) else 1


def add_arms_command(sub) -> None:
    """Register ``arms``."""
    s = sub.add_parser("arms", help="the acceptance table: `uos simulate ARM --passive J --duration 3` for every "
                                    "arm and each revolute joint passive in turn, as markdown")
    s.add_argument("--all", action="store_true", help="every arm: the bundled ones and example-robot-data's (those "
                                                      "`uos list` lists as arms, and trees with a default tip)")
    s.add_argument("--arm", nargs="+", metavar="NAME", help="these arms (with --all: added to them)")
    s.add_argument("--out", default=None, help="write the markdown table there (e.g. docs/arms.md; atomically)")
    s.add_argument("--jobs", type=positive_int, default=1, help="worker processes (default 1)")
    s.add_argument("--duration", type=positive, default=3.0, help="simulated time of each row [s] (default 3)")
    s.add_argument("--timeout", type=positive, default=300.0, help="wall-time bound of each row [s] (default 300)")
    s.set_defaults(func=_cmd_arms)
