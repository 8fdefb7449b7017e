"""A run told in words: one line per event of a log, in the console's units (mm, mm/s, rad, N m), and its name.

The console's unit convention: positions in millimetres and speeds in mm/s, with the unit written; angles in
radians (rad, rad/s); torques in N m; times in seconds. An operational component's unit follows from its name
(:func:`component_unit`): the tip's ``x``, ``y``, ``z``, polar ``r`` and ``h``, a path's ``s``, ``d``, ``d1``,
``d2`` are lengths; every other component (joint angles, ``phi``, Euler angles, rotation vectors) is an angle; the
components of a frame axis' direction (``xaxis_x``, ...) have no unit.

:func:`event_lines` turns ``log.events`` (brake commands and changes, singularity events and what the policy did,
switches of the active components, fallbacks, stops, limits, errors) into lines such as::

    t = 0.2120 s: near a dynamic singularity (measure 9.8e-03 < threshold 1.0e-02): policy 'brake' engages the
    brakes; y = 127.2 mm at 598.6 mm/s

:func:`run_name` names a run's files after the run (command, robot, passive joints, UTC time).
"""

from __future__ import annotations

import datetime as _dt
import re
from collections.abc import Sequence

import numpy as np

from .log import SimulationLog

__all__ = ["LENGTH_COMPONENTS", "component_unit", "describe_event", "event_lines", "format_component", "run_name"]

LENGTH_COMPONENTS = frozenset({"x", "y", "z", "r", "h", "s", "d", "d1", "d2"})
"""Operational components that are lengths (shown in mm on the console)."""
_UNITLESS = re.compile(r"^[xyz]axis_[xyz]$")


def component_unit(name: str) -> str:
    """The console unit of an operational component: ``"mm"`` (a length), ``"rad"`` (an angle) or ``""``."""
    if name in LENGTH_COMPONENTS:
        return "mm"
    if _UNITLESS.match(name):
        return ""
    return "rad"


def format_component(name: str, value: float, rate: float | None = None) -> str:
    """``"y = 127.2 mm at 598.6 mm/s"``: a component's value [m or rad] (and rate [m/s or rad/s]) in console units."""
    unit = component_unit(name)
    scale = 1e3 if unit == "mm" else 1.0
    fmt = ".1f" if unit == "mm" else ".4f"
    text = f"{name} = {value * scale:{fmt}}" + (f" {unit}" if unit else "")
    if rate is not None and np.isfinite(rate):
        text += f" at {rate * scale:{fmt}} {unit + '/s' if unit else '/s'}"
    return text


def _row(log: SimulationLog, t: float) -> int:
    return int(np.clip(np.searchsorted(np.asarray(log.t), t - 1e-9), 0, len(log.t) - 1)) if len(log.t) else -1


def _active_state(log: SimulationLog, t: float) -> str:
    """The active components' values and rates at time ``t`` (rates by a backward difference of the log)."""
    k = _row(log, t)
    names = list(log.component_names)
    if k < 0 or not names:
        return ""
    p = np.asarray(log.p, dtype=float).reshape(len(log.t), -1)
    if p.shape[1] != len(names):
        return ""
    rates = (p[k] - p[k - 1]) / (log.t[k] - log.t[k - 1]) if k > 0 and log.t[k] > log.t[k - 1] else None
    shown = [n for n in log.active_components if n in names] or names
    return ", ".join(format_component(n, p[k, names.index(n)], None if rates is None else rates[names.index(n)])
                     for n in shown)


def _names(items: Sequence[str] | None) -> str:
    return "[" + ", ".join(map(str, items or ())) + "]"


def describe_event(event: dict, log: SimulationLog | None = None) -> str:
    """One line for one event of ``log.events`` (``log``, when given, adds the active components' state then)."""
    t = float(event.get("t", float("nan")))
    kind = event.get("kind", "?")
    state = _active_state(log, t) if log is not None else ""
    if kind == "singularity":
        policy = event.get("policy")
        what = {"brake": "engages the brakes", "switch": "switches the active components"}.get(policy, "stops")
        thr = event.get("threshold")
        text = (f"near a dynamic singularity (measure {event.get('measure', float('nan')):.1e}"
                + (f" < threshold {thr:.1e}" if thr is not None else "") + f"): policy {policy!r} {what}")
    elif kind == "brake_command":
        text = f"brakes {'engage' if event.get('engage') else 'release'} commanded by the {event.get('source')}"
    elif kind == "brake":
        text = "brakes engaged" if event.get("engaged") else "brakes released"
    elif kind == "switch":
        text = f"switch of the active components from {_names(event.get('from'))} to {_names(event.get('to'))}"
    elif kind == "switch_back":
        text = f"switch back to the active components {_names(event.get('to'))} (measure {event['measure']:.3f})"
    elif kind == "fallback":
        text = (f"policy {event.get('from')!r} falls back to {event.get('policy')!r} for the rest of the run: "
                f"{event.get('reason', '')}")
    elif kind == "mode":
        text = f"mode {event.get('mode')}" + (f" ({event['reason']})" if event.get("reason") else "")
    elif kind == "settle":
        text = f"move done, passive joints at a turning point: {event.get('reason', 'the brakes engage')}"
    elif kind == "stop":
        text = f"stop: {event.get('reason')}"
    elif kind == "limit":
        value, limit = float(event["value"]), float(event["limit"])
        unit = "rad/s" if event.get("limit_type") == "velocity" else "rad"
        text = f"{event.get('limit_type')} limit of {event.get('joint')}: {value:.4f} {unit} past {limit:.4f} {unit}"
    elif kind == "error":
        text = f"error {event.get('error')}: {event.get('message')}"
    else:
        extra = ", ".join(f"{k} {v}" for k, v in event.items() if k not in ("t", "kind"))
        text = f"{kind}" + (f" ({extra})" if extra else "")
    return f"t = {t:.4f} s: {text}" + (f"; {state}" if state and kind in ("singularity", "switch", "switch_back",
                                                                        "fallback", "brake", "stop") else "")


def event_lines(log: SimulationLog, kinds: Sequence[str] | None = None) -> list[str]:
    """One line per event of the run (in time order), or only those of ``kinds``."""
    return [describe_event(e, log) for e in log.events if kinds is None or e.get("kind") in kinds]


def run_name(command: str, robot_name: str, passive: Sequence[str], when: _dt.datetime | None = None) -> str:
    """A file stem named after the run: ``simulate-arai2dof-passive-joint2-20261215T031500`` (UTC time).

    Characters other than letters, digits, ``.``, ``_`` and ``-`` in the robot's and joints' names become ``_``.
    """
    when = _dt.datetime.now(_dt.timezone.utc) if when is None else when
    clean = [re.sub(r"[^A-Za-z0-9._-]+", "_", s) for s in (command, robot_name, *passive)]
    joints = "-".join(clean[2:]) if len(clean) > 2 else "none"
    return f"{clean[0]}-{clean[1]}-passive-{joints}-{when.strftime('%Y%m%dT%H%M%S')}"
