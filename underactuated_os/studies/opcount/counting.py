r"""Counted scalars: floats that tally the multiplications and divisions they take part in.

**What is counted.** Multiplications and divisions of two floating-point numbers, separately; additions,
subtractions, sign changes, comparisons (pivot search) and row swaps are free. A product with a structural zero
or one (the unit diagonal of L, the zeros below a pivot) is not counted because it is never performed. The counts
are measured by running the algorithms on :class:`Counted` scalars, which refuse to be combined with plain numbers,
so no hidden constant product can slip in; the closed forms below are checked against those measurements.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ...exceptions import InvalidArgumentType

__all__ = ["Counted", "OpCount", "OpCounter", "plain_values"]


class OpCount(NamedTuple):
    """Numbers of multiplications and divisions."""

    mults: int
    divs: int

    @property
    def total(self) -> int:
        """Multiplications + divisions."""
        return self.mults + self.divs


class OpCounter:
    """Mutable tally shared by the :class:`Counted` scalars of one evaluation."""

    def __init__(self) -> None:
        self.mults = 0
        self.divs = 0

    def count(self) -> OpCount:
        """The tally so far."""
        return OpCount(self.mults, self.divs)

    def wrap(self, a) -> np.ndarray:
        """An object array of :class:`Counted` with the values of ``a`` (any shape)."""
        a = np.asarray(a, dtype=float)
        out = np.empty(a.shape, dtype=object)
        for idx in np.ndindex(a.shape):
            out[idx] = Counted(float(a[idx]), self)
        return out


class Counted:
    """A float that counts the multiplications and divisions it takes part in.

    Additions, subtractions and sign changes are free; ``abs`` returns a plain float (for pivot search). Mixing
    with anything but a :class:`Counted` of the same counter raises ``TypeError``, so an algorithm cannot
    multiply by a literal constant without it showing.

    Args:
        value: the number.
        counter: the tally it reports to.
    """

    __slots__ = ("value", "counter")

    def __init__(self, value: float, counter: OpCounter):
        self.value = float(value)
        self.counter = counter

    def _check(self, other) -> bool:
        if isinstance(other, Counted):
            if other.counter is not self.counter:
                raise InvalidArgumentType("other", other, "Counted scalars of different counters cannot be mixed",
                                          "Count one algorithm with one OpCounter.")
            return True
        return False

    def __add__(self, other):
        if not self._check(other):
            return NotImplemented
        return Counted(self.value + other.value, self.counter)

    def __sub__(self, other):
        if not self._check(other):
            return NotImplemented
        return Counted(self.value - other.value, self.counter)

    def __mul__(self, other):
        if not self._check(other):
            return NotImplemented
        self.counter.mults += 1
        return Counted(self.value * other.value, self.counter)

    def __truediv__(self, other):
        if not self._check(other):
            return NotImplemented
        self.counter.divs += 1
        return Counted(self.value / other.value, self.counter)

    def __neg__(self):
        return Counted(-self.value, self.counter)

    def __abs__(self) -> float:
        return abs(self.value)

    def __float__(self) -> float:
        return self.value

    def __repr__(self) -> str:
        return f"Counted({self.value!r})"



def plain_values(a) -> np.ndarray:
    """The float values of an array (any shape) or nested list of :class:`Counted` (or floats)."""
    return np.array([float(x) for x in np.ravel(a)], dtype=float).reshape(np.shape(a))
