"""The control loop's latency and jitter against the virtual arm (UDP, its own process), at 500 Hz and 1 kHz, with
the Python law and the compiled law, under the normal scheduler and under SCHED_FIFO; and the Fig. 6(a) step's
closed-loop result beside ``simulate``'s.

Run: ``PYTHONPATH=$PWD python benchmarks/realtime_latency.py [--rounds 3] [--out results/realtime.json]``. The
configurations are interleaved round by round; each number is the median over the rounds. The machine's load
(``os.getloadavg``) is printed before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys

import numpy as np

from underactuated_os.realtime import ControlLoop, VirtualArmClient, VirtualArmProcess
from underactuated_os.studies.paper.experiments import setup_experiment

PERIODS_S = (0.002, 0.001)
LAWS = ("python", "compiled")
PRIORITIES = (None, 20)


def _settling_s(log, band):
    outside = np.flatnonzero(np.abs(log.error[:, 0]) > band)
    return float(log.t[min(outside[-1] + 1, len(log.t) - 1)]) if outside.size else 0.0


def run_once(port, period_s, law, priority, duration_s):
    s = setup_experiment("fig6a")
    arm = VirtualArmClient(s.plant, port, q0=s.q0)
    res = ControlLoop(arm, s.controller, reference=s.reference, duration_s=duration_s, period_s=period_s, law=law,
                      priority=priority, max_overruns=10**6, watchdog_s=0.5).run()
    t = res.log.meta["timing"]
    return {"reason": res.reason, "latency_p50_ms": t["latency_s"]["p50"] * 1e3,
            "latency_p99_ms": t["latency_s"]["p99"] * 1e3, "latency_max_ms": t["latency_s"]["max"] * 1e3,
            "jitter_p50_ms": t["jitter_s"]["p50"] * 1e3, "jitter_p99_ms": t["jitter_s"]["p99"] * 1e3,
            "jitter_max_ms": t["jitter_s"]["max"] * 1e3, "overruns": t["overruns"],
            "overrun_fraction": t["overruns"] / max(t["periods"], 1),
            "final_error_m": float(abs(res.log.error[-1, 0])), "settling_s": _settling_s(res.log, 0.001),
            "peak_torque_Nm": float(np.abs(res.log.tau).max()), "priority_granted": res.log.meta["priority_granted"]}


def reference(duration_s):
    s = setup_experiment("fig6a")
    log = s.simulate(duration=duration_s)
    return {"final_error_m": float(abs(log.error[-1, 0])), "settling_s": _settling_s(log, 0.001),
            "peak_torque_Nm": float(np.abs(log.tau).max())}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--duration", type=float, default=3.0)
    p.add_argument("--out", default=None)
    args = p.parse_args()
    load_before = os.getloadavg()
    rows: dict = {}
    for _ in range(args.rounds):
        for period in PERIODS_S:
            for prio in PRIORITIES:  # one virtual arm at a time (a SCHED_FIFO arm would starve a normal one)
                extra = {} if prio is None else {"priority": prio}
                with VirtualArmProcess("arai2dof", period_s=period, **extra) as arm:
                    for law in LAWS:
                        print(f"{period * 1e3:g} ms, {law}, priority {prio}", file=sys.stderr, flush=True)
                        r = run_once(arm.port, period, law, prio, args.duration)
                        rows.setdefault((period, law, prio), []).append(r)
    load_after = os.getloadavg()
    table = []
    for (period, law, prio), rs in rows.items():
        med = {k: statistics.median(r[k] for r in rs) for k in rs[0] if isinstance(rs[0][k], int | float)
               and not isinstance(rs[0][k], bool)}
        med.update({"rate_Hz": round(1 / period), "law": law, "scheduler": "SCHED_FIFO" if prio else "normal",
                    "reasons": sorted({r["reason"] for r in rs}),
                    "priority_granted": all(r["priority_granted"] for r in rs) if prio else False})
        table.append(med)
    out = {"load_before": load_before, "load_after": load_after, "cpus": os.cpu_count(), "rounds": args.rounds,
           "duration_s": args.duration, "simulate": reference(args.duration), "loop": table}
    print(json.dumps(out, indent=1))
    if args.out:
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
