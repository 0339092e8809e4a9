"""Interval arithmetic and second-order interval jets, vectorised over many boxes at once.

An :class:`Interval` holds arrays ``lo <= hi`` (any common shape): each element is one
closed interval. Every operation returns an interval that contains every value the
operation can take on its arguments' intervals (the natural interval extension), rounded
outward: IEEE-754 sums and products are correctly rounded, so moving each computed end one
unit in the last place outward (``nextafter``) keeps the enclosure rigorous; sine and cosine
(libm, within one ulp) are moved two.

A :class:`Jet` is a truncated Taylor expansion in time of a function along a time interval:
``(f, f', f'')``, each an :class:`Interval` that encloses that derivative at every instant
of the interval. Sums and products follow the Leibniz rule and ``sin``/``cos`` the chain
rule, so evaluating an expression on jets whose parts enclose ``q(t)``, ``q'(t)``,
``q''(t)`` gives an enclosure of the expression's second time derivative over the whole
interval. Python floats stand for exact constants (their derivatives are zero).
"""

from __future__ import annotations

import math
from typing import Union

import numpy as np

_TWO_PI = 2.0 * math.pi


def _down(x: np.ndarray, steps: int = 1) -> np.ndarray:
    for _ in range(steps):
        x = np.nextafter(x, -np.inf)
    return x


def _up(x: np.ndarray, steps: int = 1) -> np.ndarray:
    for _ in range(steps):
        x = np.nextafter(x, np.inf)
    return x


class Interval:
    """Closed intervals ``[lo, hi]`` elementwise (arrays of one shape)."""

    __slots__ = ("hi", "lo")

    def __init__(self, lo: np.ndarray, hi: np.ndarray) -> None:
        self.lo = lo
        self.hi = hi

    @classmethod
    def point(cls, x: np.ndarray) -> Interval:
        """Degenerate intervals ``[x, x]``."""
        x = np.asarray(x, dtype=float)
        return cls(x, x)

    @classmethod
    def around(cls, centre: np.ndarray, radius: np.ndarray) -> Interval:
        """``[centre - radius, centre + radius]`` rounded outward (``radius >= 0``)."""
        return cls(_down(centre - radius), _up(centre + radius))

    def __add__(self, other: Interval | float) -> Interval:
        if isinstance(other, Interval):
            return Interval(_down(self.lo + other.lo), _up(self.hi + other.hi))
        if other == 0.0:
            return self
        return Interval(_down(self.lo + other), _up(self.hi + other))

    __radd__ = __add__

    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __sub__(self, other: Interval | float) -> Interval:
        return self + (-other)

    def __rsub__(self, other: float) -> Interval:
        return (-self) + other

    def __mul__(self, other: Interval | float) -> Interval:
        if isinstance(other, Interval):
            p = (self.lo * other.lo, self.lo * other.hi, self.hi * other.lo,
                 self.hi * other.hi)
            return Interval(_down(np.minimum(np.minimum(p[0], p[1]), np.minimum(p[2], p[3]))),
                            _up(np.maximum(np.maximum(p[0], p[1]), np.maximum(p[2], p[3]))))
        if other >= 0.0:
            return Interval(_down(self.lo * other), _up(self.hi * other))
        return Interval(_down(self.hi * other), _up(self.lo * other))

    __rmul__ = __mul__

    def square(self) -> Interval:
        """``{x^2}``: tighter than ``x * x`` (never negative)."""
        a, b = self.lo * self.lo, self.hi * self.hi
        straddles = (self.lo <= 0.0) & (self.hi >= 0.0)
        return Interval(np.where(straddles, 0.0, _down(np.minimum(a, b))),
                        _up(np.maximum(a, b)))

    def magnitude(self) -> np.ndarray:
        """``max |x|`` over each interval."""
        return np.maximum(np.abs(self.lo), np.abs(self.hi))


def _contains_phase(x: Interval, phase: float) -> np.ndarray:
    """Whether ``[lo, hi]`` holds a point ``phase + 2 pi k`` for some integer k."""
    k = np.ceil((x.lo - phase) / _TWO_PI)
    return phase + _TWO_PI * k <= x.hi


def interval_sin(x: Interval) -> Interval:
    """Enclosure of ``sin`` over each interval: the ends, and +-1 where a peak lies inside."""
    a, b = np.sin(x.lo), np.sin(x.hi)
    lo = np.where(_contains_phase(x, -0.5 * math.pi), -1.0, _down(np.minimum(a, b), 2))
    hi = np.where(_contains_phase(x, 0.5 * math.pi), 1.0, _up(np.maximum(a, b), 2))
    whole = (x.hi - x.lo) >= _TWO_PI
    return Interval(np.maximum(np.where(whole, -1.0, lo), -1.0),
                    np.minimum(np.where(whole, 1.0, hi), 1.0))


def interval_cos(x: Interval) -> Interval:
    """Enclosure of ``cos`` over each interval: the ends, and +-1 where a peak lies inside."""
    a, b = np.cos(x.lo), np.cos(x.hi)
    lo = np.where(_contains_phase(x, math.pi), -1.0, _down(np.minimum(a, b), 2))
    hi = np.where(_contains_phase(x, 0.0), 1.0, _up(np.maximum(a, b), 2))
    whole = (x.hi - x.lo) >= _TWO_PI
    return Interval(np.maximum(np.where(whole, -1.0, lo), -1.0),
                    np.minimum(np.where(whole, 1.0, hi), 1.0))


Scalar = Union["Jet", float]


class Jet:
    """``(f, f', f'')`` over a time interval, each part an :class:`Interval` enclosure."""

    __slots__ = ("d1", "d2", "f")

    def __init__(self, f: Interval, d1: Interval, d2: Interval) -> None:
        self.f = f
        self.d1 = d1
        self.d2 = d2

    def __add__(self, other: Scalar) -> Jet:
        if isinstance(other, Jet):
            return Jet(self.f + other.f, self.d1 + other.d1, self.d2 + other.d2)
        return Jet(self.f + other, self.d1, self.d2)

    __radd__ = __add__

    def __neg__(self) -> Jet:
        return Jet(-self.f, -self.d1, -self.d2)

    def __sub__(self, other: Scalar) -> Jet:
        return self + (-other)

    def __rsub__(self, other: float) -> Jet:
        return (-self) + other

    def __mul__(self, other: Scalar) -> Jet:
        if isinstance(other, Jet):
            # Leibniz: (fg)' = f'g + fg', (fg)'' = f''g + 2 f'g' + fg''
            return Jet(self.f * other.f,
                       self.d1 * other.f + self.f * other.d1,
                       self.d2 * other.f + (self.d1 * other.d1) * 2.0 + self.f * other.d2)
        return Jet(self.f * other, self.d1 * other, self.d2 * other)

    __rmul__ = __mul__


class Value(Jet):
    """A jet that carries only its value enclosure ``f`` (``d1``, ``d2`` are not tracked):
    the same expressions then enclose the value alone, at a fifth of the work."""

    __slots__ = ()

    def __init__(self, f: Interval) -> None:
        # No derivative parts. A full Jet combined with a Value gives a Value: Python calls
        # the subclass's reflected operator first, so a Jet never reads these.
        self.f = f
        self.d1 = self.d2 = None  # type: ignore[assignment]

    def __add__(self, other: Scalar) -> Value:
        return Value(self.f + (other.f if isinstance(other, Jet) else other))

    __radd__ = __add__

    def __neg__(self) -> Value:
        return Value(-self.f)

    def __mul__(self, other: Scalar) -> Value:
        return Value(self.f * (other.f if isinstance(other, Jet) else other))

    __rmul__ = __mul__


def jet_sin_cos(x: Jet) -> tuple[Jet, Jet]:
    """``(sin x, cos x)`` by the chain rule: ``sin'' = cos x'' - sin x'^2`` and
    ``cos'' = -sin x'' - cos x'^2`` (values only for a :class:`Value`)."""
    if isinstance(x, Value):
        return Value(interval_sin(x.f)), Value(interval_cos(x.f))
    s, c = interval_sin(x.f), interval_cos(x.f)
    d1_sq = x.d1.square()
    return (Jet(s, c * x.d1, c * x.d2 - s * d1_sq),
            Jet(c, -(s * x.d1), -(s * x.d2) - c * d1_sq))


def mul(a: Scalar, b: Scalar) -> Scalar:
    """``a * b`` for jets and exact constants (two constants stay a float; an exact zero
    stays 0.0, so terms that vanish cost nothing)."""
    if (not isinstance(a, Jet) and a == 0.0) or (not isinstance(b, Jet) and b == 0.0):
        return 0.0
    if isinstance(a, Jet):
        return a * b
    if isinstance(b, Jet):
        return b * a
    return a * b


def add(a: Scalar, b: Scalar) -> Scalar:
    """``a + b`` for jets and exact constants."""
    if isinstance(a, Jet):
        return a + b
    if isinstance(b, Jet):
        return b + a
    return a + b


__all__ = ["Interval", "Jet", "Value", "add", "interval_cos", "interval_sin", "jet_sin_cos", "mul"]
