"""``uos view LOG``: play a saved run in a local meshcat viewer, or write it as a self-contained HTML file."""

from __future__ import annotations

import argparse
import time

from ..exceptions import InvalidArgument, LogFileError, VisualizationError
from ..simulation.log import SimulationLog
from ..viz import play, record_html, robot_for_log, start_viewer, stop_viewer
from ..viz.scene import DEFAULT_FPS, check_rate_fps
from .common import add_limits_arg, input_file, limits_from_args, output_file

__all__ = ["add_view_command"]


def add_view_command(subparsers) -> argparse.ArgumentParser:
    """Register ``uos view LOG`` on an argparse subparsers object; its ``func`` returns an exit code."""
    p = subparsers.add_parser(
        "view", help="play a saved run (.npz log) in meshcat, or export it to a self-contained HTML file",
        description="Play a run saved by SimulationLog.save_npz in a local meshcat viewer (127.0.0.1 only), or "
                    "write it as an HTML file that plays offline (--html).")
    p.add_argument("log", help="the .npz log")
    p.add_argument("--robot", default=None,
                   help="bundled arm, URDF path or example-robot-data name (default: the log's meta['plant'], "
                        "else arai2dof)")
    p.add_argument("--passive", nargs="+", metavar="JOINT",
                   help="passive joints (default: the log's joints without a motor)")
    p.add_argument("--rate", type=float, default=1.0, help="playback speed, times real time (default 1)")
    p.add_argument("--fps", type=float, default=DEFAULT_FPS, help=f"frames per simulated second (default "
                                                                  f"{DEFAULT_FPS:g})")
    p.add_argument("--html", metavar="OUT", help="write a self-contained HTML animation to OUT instead of serving")
    p.add_argument("--open", action="store_true", help="open the viewer in the default web browser")
    p.add_argument("--no-wait", action="store_true", help="play at once, without waiting for a browser")
    p.add_argument("--once", action="store_true",
                   help="play once (default: replay in a loop until Ctrl-C; the HTML animation loops too)")
    p.add_argument("--loop", action="store_true", help=argparse.SUPPRESS)  # the default now; kept for old scripts
    add_limits_arg(p)
    p.set_defaults(func=_cmd_view)
    return p


def _cmd_view(args) -> int:
    try:
        input_file(args.log, "LOG")
        log = SimulationLog.load(args.log)
    except (InvalidArgument, LogFileError) as e:  # missing, truncated, not an .npz, not a log
        reason = e.reason if isinstance(e, LogFileError) else e.expected
        raise VisualizationError(f"cannot read the log {args.log!r}: {reason}. Give a .npz written by "
                                 "SimulationLog.save_npz.") from e
    if args.html:
        output_file(args.html, "--html")
    robot = robot_for_log(log, args.robot, args.passive)
    loop = not args.once
    if args.html:
        out = record_html(robot, log, args.html, rate=args.rate, fps=args.fps, loop=loop,
                          limits=limits_from_args(args))
        print(f"wrote {out}: open it in a browser (no network needed); it plays "
              f"{'in a loop' if loop else 'once'}, Open Controls -> Animations pauses, replays (reset, play) and "
              "scrubs it")
        return 0
    check_rate_fps(args.rate, args.fps)
    vis, url = start_viewer(open_browser=args.open)
    print(f"meshcat viewer: {url}")
    try:
        if not args.no_wait:
            print("waiting for a browser to open it (Ctrl-C to quit) ...")
        limits = limits_from_args(args)
        if loop:
            print("playing in a loop (Ctrl-C to quit; --once to play once, --rate to change the speed)")
        play(robot, log, rate=args.rate, fps=args.fps, viewer=vis, wait_for_browser=not args.no_wait, limits=limits)
        while loop:
            play(robot, log, rate=args.rate, fps=args.fps, viewer=vis, camera=False, limits=limits)
        print(f"done; the viewer stays up until Ctrl-C (replay: uos view {args.log}, or --html OUT.html for a file)")
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        return 0
    finally:
        stop_viewer()
