"""``uos bench``: multiplication counts against the paper's, speed ratios, the README's speed table."""

from __future__ import annotations

import sys

__all__ = ["add_bench_command"]


def _cmd_bench(args) -> int:
    from ..studies import bench, opcount
    from .common import input_file, output_file

    if args.plot:
        output_file(args.plot, "--plot")
    if args.readme:
        readme = output_file(input_file(args.readme, "--readme"), "--readme")
        bench.check_readme(readme)  # the markers of the table, before the timings run
    if args.table:
        print(opcount.format_table(opcount.table()))
    if args.plot:
        print("wrote", opcount.plot_counts(args.plot))
    if args.readme or args.timing:
        rows = bench.ratio_table()
        sim = bench.simulator_speed()
        maps = {n: bench.singularity_map_time(n) for n in ("arai2dof", "planar3", "vertical2")}
        try:
            compiled, compiled_sim = bench.compiled_rows(), bench.compiled_simulator_speed()
            plant_sim = bench.simulator_speed(engine="compiled")
        except ImportError:
            compiled, compiled_sim, plant_sim = {}, None, None
        text = bench.markdown(rows, sim, maps, compiled, compiled_sim, plant_sim)
        text += "\n\n" + bench.speed_markdown(bench.simulator_peers(), bench.control_step_tight())
        print(text)
        if args.readme:
            bench.update_readme(args.readme, text)
            print("updated", args.readme)
    elif args.peers:  # the simulator against its peers alone (the table's Fig. 6(a) lines), to iterate on
        print(bench.speed_markdown(bench.simulator_peers(), bench.control_step_tight()))
    if not (args.table or args.plot or args.readme or args.timing or args.peers):
        print("nothing to do: pass --table, --plot PATH, --timing, --peers or --readme docs/speed.md", file=sys.stderr)
        return 2
    return 0


def add_bench_command(sub) -> None:
    """Register ``bench``."""
    s = sub.add_parser("bench", help="multiplication counts against the paper, and speed ratios")
    s.add_argument("--table", action="store_true", help="print the multiplication-count table (n = 2..12)")
    s.add_argument("--plot", metavar="PNG", help="plot ours and the paper's count against n")
    s.add_argument("--timing", action="store_true", help="time the control step, simulator and maps")
    s.add_argument("--peers", action="store_true",
                   help="time only simulate (Python and compiled plant) against its peers on Fig. 6(a), and print "
                        "those lines of the table (not written to a file)")
    s.add_argument("--readme", metavar="FILE",
                   help="time them and rewrite the speed table between the bench markers of FILE (docs/speed.md)")
    s.set_defaults(func=_cmd_bench)
