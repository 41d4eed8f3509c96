"""Unit conversions at the edges of petalsim: SI inside, degrees and millimetres outside.

Inside petalsim and in its library API every quantity is SI and every angle is in radians. This
module converts what users write: the quantities with units of scenario and sweep files
(:func:`to_si`, :func:`from_si`, the display units of :mod:`petalsim.schema`), the CLI's options and
the paper's stiffness and damping units. Output for people (plots, report figures, summary
lines, the fixed reference angles of the model's geometry) scales SI values to display units
where it prints them, with ``np.degrees`` or a factor named there.
"""
from __future__ import annotations

import numpy as np

DEG = np.pi / 180.0          #: one degree [rad]
MM = 1.0e-3                  #: one millimetre [m]
GPA = 1.0e9                  #: one gigapascal [Pa]
MPA = 1.0e6                  #: one megapascal [Pa]


def deg_to_rad(x):
    """Degrees -> radians (scalars or arrays)."""
    return np.asarray(x, dtype=float) * DEG if np.ndim(x) else float(x) * DEG


def nmm_per_deg_to_nm_per_rad(k):
    """Torsional stiffness N mm/deg -> N m/rad (30 N mm/deg = 1.7189 N m/rad)."""
    return float(k) * MM / DEG


def nmms_per_deg_to_nms_per_rad(c):
    """Torsional damping N mm s/deg -> N m s/rad."""
    return float(c) * MM / DEG


# ---- quantities with units (scenario files) ------------------------------------------------
# A unit expression is a product of symbols with optional integer exponents, separated by spaces
# or '*', and '/' divides by everything after it up to the next '/': "N mm/deg", "kg/m^3",
# "N m s/rad", "deg/s^2", "m s^-1". Angles are a dimension of their own here (so that "85 deg"
# is no length and "500 rad" is no stiffness), with the radian as its SI unit.
import math as _math
import re as _re

from .errors import InputError as _InputError

#: dimension exponents (length, mass, time, angle)
_L, _M, _T, _A = (1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1)
_N = (1, 1, -2, 0)
_PA = (-1, 1, -2, 0)
_SYMBOLS: dict[str, tuple[float, tuple[int, int, int, int]]] = {
    "m": (1.0, _L), "cm": (1e-2, _L), "mm": (MM, _L), "um": (1e-6, _L), "µm": (1e-6, _L),
    "nm": (1e-9, _L), "km": (1e3, _L),
    "kg": (1.0, _M), "g": (1e-3, _M),
    "s": (1.0, _T), "ms": (1e-3, _T), "min": (60.0, _T), "h": (3600.0, _T),
    "N": (1.0, _N), "mN": (1e-3, _N), "kN": (1e3, _N),
    "J": (1.0, (2, 1, -2, 0)),
    "Pa": (1.0, _PA), "kPa": (1e3, _PA), "MPa": (MPA, _PA), "GPa": (GPA, _PA),
    "rad": (1.0, _A), "mrad": (1e-3, _A), "urad": (1e-6, _A), "deg": (DEG, _A),
    "arcmin": (DEG / 60.0, _A), "arcsec": (DEG / 3600.0, _A),
    "Hz": (1.0, (0, 0, -1, 0)),
    "1": (1.0, (0, 0, 0, 0)),
}
_DIM_NAMES = {
    (0, 0, 0, 0): "dimensionless number", _L: "length", _M: "mass", _T: "time", _A: "angle",
    (0, 0, -1, 1): "angular rate", (0, 0, -2, 1): "angular acceleration", _N: "force",
    _PA: "pressure or modulus", (-3, 1, 0, 0): "density", (2, 1, -2, -1): "torsional stiffness",
    (2, 1, -1, -1): "torsional damping", (2, 1, -2, 0): "torque or energy", (1, 0, -1, 0): "velocity",
    (0, 0, -1, 0): "frequency",
}
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_QUANTITY = _re.compile(rf"^\s*({_NUMBER}|[-+]?inf|nan)\s*(.*?)\s*$")
_TOKEN = _re.compile(r"^([^\s^*]+?)(?:(?:\^|\*\*)([-+]?\d+))?$")


def parse_unit(text: str) -> tuple[float, tuple[int, int, int, int]]:
    """Factor to SI and dimension exponents ``(length, mass, time, angle)`` of a unit expression.

    Raises ``ValueError`` for an unknown symbol or a malformed expression.

    >>> parse_unit("N mm/deg")[1]
    (2, 1, -2, -1)
    >>> parse_unit("kg/m^3")
    (1.0, (-3, 1, 0, 0))
    """
    text = text.strip()
    if not text:
        raise ValueError("empty unit")
    factor, dims = 1.0, [0, 0, 0, 0]
    for i, part in enumerate(text.split("/")):
        tokens = [t for t in _re.split(r"[\s*·]+", part.strip().strip("()")) if t]
        if not tokens:
            raise ValueError(f"malformed unit {text!r}")
        for tok in tokens:
            m = _TOKEN.match(tok)
            if not m or m.group(1) not in _SYMBOLS:
                raise ValueError(f"unknown unit {tok!r} in {text!r} (known: {', '.join(_SYMBOLS)})")
            f, d = _SYMBOLS[m.group(1)]
            p = int(m.group(2) or 1) * (-1 if i > 0 else 1)
            factor *= f ** p
            dims = [a + p * b for a, b in zip(dims, d)]
    return factor, tuple(dims)


def dimension_name(dims) -> str:
    """A readable name of the dimension ``(length, mass, time, angle)``, e.g. ``'length'``."""
    dims = tuple(dims)
    if dims in _DIM_NAMES:
        return _DIM_NAMES[dims]
    return "[" + " ".join(f"{s}^{p}" for s, p in zip(("m", "kg", "s", "rad"), dims) if p) + "]"


def si_unit(dims) -> str:
    """The SI unit expression of a dimension, e.g. ``(2, 1, -2, -1) -> 'kg m^2 s^-2 rad^-1'``."""
    parts = [s if p == 1 else f"{s}^{p}" for s, p in zip(("kg", "m", "s", "rad"),
                                                        (dims[1], dims[0], dims[2], dims[3])) if p]
    return " ".join(parts) or "1"


def to_si(value, unit: str, *, name: str = "value") -> float:
    """Convert ``value`` to SI: a plain number is in ``unit``; a string carries its own unit.

    The string's unit must have the dimension of ``unit``. Every error is an
    :class:`~petalsim.errors.InputError` whose one line names ``name``.

    Parameters
    ----------
    value
        A number (in ``unit``) or a string ``"<number> <unit>"`` such as ``"0.5 m"``,
        ``"85 deg"``, ``"30 N mm/deg"``.
    unit
        The display unit of the quantity, e.g. ``"mm"``; ``"1"`` for a pure number.
    name
        The field path used in error messages.

    Examples
    --------
    >>> to_si(500, "mm"), to_si("0.5 m", "mm"), round(to_si("85 deg", "deg"), 6)
    (0.5, 0.5, 1.48353)
    """
    factor, dims = parse_unit(unit)
    what = dimension_name(dims)
    what = ("an " if what[0] in "aeiou" else "a ") + what
    example = "" if unit == "1" else f" or a string with a unit such as '1 {unit}'"
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise _InputError(f"{name}: expected {what} (a number in {unit}{example}), got {value!r}")
    if unit == "1" and (isinstance(value, (str, bool)) or not isinstance(value, (int, float))):
        raise _InputError(f"{name}: expected a plain number, got {value!r}")
    if isinstance(value, str):
        m = _QUANTITY.match(value)
        if not m:
            raise _InputError(f"{name}: expected {what} (a number in {unit}{example}), got {value!r}")
        number, text = float(m.group(1)), m.group(2)
        if not text:
            raise _InputError(f"{name}: {value!r} has no unit; write a plain number (in {unit}) "
                              f"or a number with a unit such as '{m.group(1)} {unit}'")
        try:
            f, d = parse_unit(text)
        except ValueError as exc:
            raise _InputError(f"{name}: {value!r}: {exc}") from None
        if d != dims:
            got = dimension_name(d)
            got = ("an " if got[0] in "aeiou" else "a ") + got
            raise _InputError(f"{name}: {value!r} is {got}, expected {what} "
                              f"(e.g. '{m.group(1)} {unit}')")
        si = number * f
    else:
        si = float(value) * factor
    if not _math.isfinite(si):
        raise _InputError(f"{name}: must be finite, got {value!r}")
    return si


def from_si(value: float, unit: str) -> float:
    """The number ``d`` in ``unit`` that :func:`to_si` turns back into exactly ``value``.

    Starts from ``value / factor`` and moves by a few ulps if needed, so that a scenario written
    in display units reads back bit-identical. Raises ``ValueError`` when no such number exists
    (the caller then writes ``value`` with the SI unit instead).

    >>> from_si(0.5, "mm"), from_si(to_si(85, "deg"), "deg")
    (500.0, 85.0)
    """
    factor, _ = parse_unit(unit)
    value = float(value)
    d = value / factor
    if factor == 1.0:
        return d
    candidates = [d]
    lo = hi = d
    for _ in range(8):
        lo, hi = np.nextafter(lo, -np.inf), np.nextafter(hi, np.inf)
        candidates += [float(lo), float(hi)]
    exact = [c for c in candidates if c * factor == value]
    if not exact:
        raise ValueError(f"{value!r} has no exact representation in {unit}")
    return min(exact, key=lambda c: len(repr(c)))
