"""Argument checks shared by every boundary of the package: finite numbers, signs, ranges, shapes, types.

Each check returns the value converted (a float, an int, a float array) or raises
:class:`~underactuated_os.exceptions.InvalidArgument` (:class:`~underactuated_os.exceptions.InvalidArgumentType`
for a value of the wrong type) naming the field, the value it was given, what it must be and how to fix it. The
constructors, ``simulate`` and the loaders call them first, so that a bad number is refused where it enters and
never travels into a run as a silent wrong result.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Sequence

import numpy as np

from .exceptions import InvalidArgument, InvalidArgumentType

__all__ = ["check_choice", "check_int", "check_number", "check_optional_number", "check_strings", "check_vector"]


def _bound_text(low: float | None, high: float | None, low_open: bool, high_open: bool, unit: str) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:g}")
    where = " and ".join(parts)
    return "a finite number" + (f" {where}" if where else "") + (f" [{unit}]" if unit else "")


def check_number(field: str, value, *, low: float | None = None, high: float | None = None, low_open: bool = False,
                 high_open: bool = False, unit: str = "", fix: str = "", allow_inf: bool = False) -> float:
    """``value`` as a float, checked finite (``allow_inf``: +inf allowed) and within ``[low, high]`` (an open end
    with ``low_open`` / ``high_open``).

    Raises:
        InvalidArgumentType: not a real number (a string, a list, a bool, None).
        InvalidArgument: NaN, infinite, or out of range.
    """
    expected = _bound_text(low, high, low_open, high_open, unit)
    if allow_inf:
        expected += " (or inf)"
    if isinstance(value, bool) or not isinstance(value, numbers.Real | np.ndarray) or (
            isinstance(value, np.ndarray) and value.shape != ()):
        raise InvalidArgumentType(field, value, f"it must be {expected}, not a {type(value).__name__}", fix)
    x = float(value)
    if math.isnan(x) or (math.isinf(x) and not (allow_inf and x > 0)):
        raise InvalidArgument(field, value, f"it must be {expected}", fix)
    if low is not None and (x < low or (low_open and x == low)):
        raise InvalidArgument(field, value, f"it must be {expected}", fix)
    if high is not None and (x > high or (high_open and x == high)):
        raise InvalidArgument(field, value, f"it must be {expected}", fix)
    return x


def check_optional_number(field: str, value, **kw) -> float | None:
    """:func:`check_number`, with None passed through (an optional setting)."""
    return None if value is None else check_number(field, value, **kw)


def check_int(field: str, value, *, low: int | None = None, high: int | None = None, fix: str = "") -> int:
    """``value`` as an int (an integral float like ``4.0`` is accepted), within ``[low, high]``."""
    where = " and ".join(p for p in (f">= {low}" if low is not None else "", f"<= {high}" if high is not None
                                     else "") if p)
    expected = "an integer" + (f" {where}" if where else "")
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidArgumentType(field, value, f"it must be {expected}, not a {type(value).__name__}", fix)
    if isinstance(value, numbers.Integral):
        n = int(value)
    elif math.isfinite(float(value)) and float(value).is_integer():
        n = int(value)
    else:
        raise InvalidArgument(field, value, f"it must be {expected}", fix)
    if (low is not None and n < low) or (high is not None and n > high):
        raise InvalidArgument(field, value, f"it must be {expected}", fix)
    return n


def check_vector(field: str, value, shape: tuple[int, ...] | None = None, *, low: float | None = None,
                 low_open: bool = False, unit: str = "", fix: str = "", allow_inf: bool = False,
                 broadcast: bool = False) -> np.ndarray:
    """``value`` as a float array of ``shape`` (None: any 1-D shape; ``broadcast``: a number or an array that
    broadcasts to ``shape``), every entry finite (``allow_inf``: +inf allowed) and >= ``low`` (> with ``low_open``).
    """
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgumentType(field, value, "it must be numbers" + (f" of shape {shape}" if shape else ""),
                                  fix) from None
    if shape is None:
        if a.ndim != 1:
            raise InvalidArgument(field, value, f"it must be a 1-D array, got shape {a.shape}", fix)
    elif broadcast:
        try:
            a = np.broadcast_to(a, shape).copy()
        except ValueError:
            raise InvalidArgument(field, value, f"it must be a number or have shape {shape}, got shape {a.shape}",
                                  fix) from None
    elif a.shape != tuple(shape):
        raise InvalidArgument(field, value, f"it must have shape {tuple(shape)}, got shape {a.shape}", fix)
    bad = np.isnan(a) | (np.isinf(a) & ~((a > 0) & allow_inf))
    unit_text = f" [{unit}]" if unit else ""
    if bad.any():
        first = int(np.argmax(bad.ravel()))
        raise InvalidArgument(field, value, f"every entry must be finite{unit_text} (entry {first} is not)", fix)
    if low is not None:
        below = (a <= low) if low_open else (a < low)
        if below.any():
            raise InvalidArgument(field, value, f"every entry must be {'>' if low_open else '>='} {low:g}{unit_text}",
                                  fix)
    return a


def check_choice(field: str, value, choices: Sequence, fix: str = ""):
    """``value`` if it is one of ``choices`` (compared with ==), else :class:`InvalidArgument` listing them."""
    try:
        ok = value in tuple(choices)
    except TypeError:  # unhashable or incomparable
        ok = False
    if not ok:
        raise InvalidArgument(field, value, f"it must be one of {list(choices)}", fix)
    return value


def check_strings(field: str, value, fix: str = "") -> list[str]:
    """A list of names from a name or an iterable of names; anything else is :class:`InvalidArgumentType`."""
    if isinstance(value, str):
        return [value]
    if not isinstance(value, Iterable) or isinstance(value, bytes | dict):
        raise InvalidArgumentType(field, value, f"it must be a name or a list of names, not a "
                                                f"{type(value).__name__}", fix)
    out = list(value)
    for item in out:
        if not isinstance(item, str):
            raise InvalidArgumentType(field, value, f"every entry must be a name (a string), {item!r} is a "
                                                    f"{type(item).__name__}", fix)
    return out
