"""``uos reproduce``: the paper's experiments into a folder (what ``make demo`` runs)."""

from __future__ import annotations

import time
from pathlib import Path

from ..exceptions import InvalidArgument
from ..progress import progress_bar, set_quiet
from .common import output_dir, positive

__all__ = ["add_reproduce_command"]


def _cmd_reproduce(args) -> int:
    from ..studies.paper import all_keys, reproduce

    keys = args.only or None
    if keys:
        unknown = [k for k in keys if k not in all_keys()]
        if unknown:
            raise InvalidArgument("--only", " ".join(unknown), f"unknown experiment(s) {unknown}",
                                  f"Choose among {', '.join(all_keys())}.")
    output_dir(args.out)
    t0 = time.perf_counter()
    print(f"reproducing Arai, Tanie & Tachi (1993) Sec. V on arai2dof into {args.out}/ "
          f"(triple pole at -{args.pole:g} rad/s)")
    set_quiet(args.quiet)
    todo = keys or all_keys()
    with progress_bar(len(todo), "experiments") as bar:
        def done(line: str) -> None:  # reproduce prints one line per experiment when it is done
            bar.print(line)
            bar.advance()

        reproduce(args.out, pole_rad_s=args.pole, keys=keys, progress=done, budget=args.budget)
    print(f"wrote {Path(args.out) / 'summary.md'} and {Path(args.out) / 'summary.json'} "
          f"in {time.perf_counter() - t0:.1f} s")
    return 0


def add_reproduce_command(sub) -> None:
    """Register ``reproduce``."""
    s = sub.add_parser("reproduce", help="reproduce the paper's experiments (Fig. 6-12, payload, positioning, "
                                         "two passive joints, minimum speed) with plots and playbacks")
    s.add_argument("--out", default="results", help="output directory (default: results)")
    s.add_argument("--pole", type=positive, default=10.0, help="triple pole of the PID loop [rad/s] (default 10)")
    s.add_argument("--only", nargs="+", metavar="KEY",
                   help="run only these experiments (e.g. fig6a fig8; the hardware-like runs and their error "
                        "budget are the key hardware_like: --only fig6a hardware_like)")
    s.add_argument("--quiet", action="store_true", help="no progress bar on stderr (it is drawn only on a terminal)")
    s.add_argument("--budget", choices=("fast", "full", "sweep", "off"), default="fast",
                   help="the hardware-like runs' error budget: the effects that set the level alone (fast, default), "
                        "every effect alone (full), full and the sensitivity sweeps of the assumptions with the "
                        "assumption sets' table (sweep, about 20 min on 2 cores), or none (off)")
    s.set_defaults(func=_cmd_reproduce)
