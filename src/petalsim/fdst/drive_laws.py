"""Servo drive laws: the hinge's travel as a function of time, and shapers that leave less ringing.

A law is a normalized rise ``s(tau)`` from ``s(0) = 0`` to ``s(1) = 1`` over ``tau = t / T`` with
its first two derivatives; the hinge angle still to go is ``theta(t) = theta0 (1 - s(t / T))``.

Rises (the classical cam laws, e.g. Norton, *Cam Design and Manufacturing Handbook*, 2009, ch. 3):

* ``cycloidal``: ``s = tau - sin(2 pi tau) / (2 pi)``; rate and acceleration zero at both ends,
  the jerk jumps there;
* ``poly345``: ``s = 10 tau^3 - 15 tau^4 + 6 tau^5``; rate and acceleration zero at both ends;
* ``poly4567``: ``s = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7``; rate, acceleration and jerk zero
  at both ends.

A law of duration ``T`` spreads its acceleration over frequencies up to about ``1 / T``; a mode of
frequency ``f >> 1 / T`` keeps what the law's start and end leave, which interfere as
``sin^2(pi f T)`` (docs/model.md, Residual vibration). An input shaper (Singer & Seering 1990,
"Preshaping command inputs to reduce system vibration", J. Dyn. Sys. Meas. Control 112:76-82;
Singhose, Seering & Singer 1994 for EI) convolves the rise with a few impulses ``A_i`` at times
``t_i`` chosen so that a mode of frequency ``f`` and damping ratio ``zeta`` is left at rest:

* ZV: ``A = (1, K) / (1 + K)``, ``t = (0, T_d / 2)``;
* ZVD: ``A = (1, 2 K, K^2) / (1 + K)^2``, ``t = (0, T_d / 2, T_d)`` (zero slope of the residual
  against the frequency too: robust to a frequency error);
* EI: ``A = ((1 + V) / 4, (1 - V) / 2, (1 + V) / 4)``, ``t = (0, T_d / 2, T_d)`` with the residual
  allowed to rise to ``V`` = 5% at the design frequency, in exchange for a wider band below it
  (the undamped form),

with ``K = exp(-zeta pi / sqrt(1 - zeta^2))`` and the damped period ``T_d = 1 / (f sqrt(1 - zeta^2))``.
The shaped law ``s_shaped(t) = sum_i A_i s((t - t_i) / T_b)`` (each term zero before its ``t_i``,
one after ``t_i + T_b``) keeps the rise's smoothness, reaches exactly 1 (the amplitudes sum to 1)
and takes ``T = T_b + t_last``: the shaper's length is taken from the law's duration.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["RISES", "SHAPERS", "Shaper", "shaper", "rise", "DriveLaw"]

#: the smooth rises: name -> (s, s', s'') of tau in [0, 1]
RISES = ("cycloidal", "poly345", "poly4567")
#: the input shapers
SHAPERS = ("zv", "zvd", "ei")
#: the EI shaper's allowed residual at its design frequency
EI_TOLERANCE = 0.05


def rise(name: str, tau: float) -> tuple[float, float, float]:
    """``(s, ds/dtau, d2s/dtau2)`` of the rise ``name`` at ``tau`` (clipped to [0, 1])."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    if name == "cycloidal":
        w = 2.0 * math.pi
        return tau - math.sin(w * tau) / w, 1.0 - math.cos(w * tau), w * math.sin(w * tau)
    x = tau
    if name == "poly345":
        return (x ** 3 * (10.0 - 15.0 * x + 6.0 * x * x),
                30.0 * x * x * (1.0 - x) ** 2,
                60.0 * x * (1.0 - x) * (1.0 - 2.0 * x))
    if name == "poly4567":
        return (x ** 4 * (35.0 - 84.0 * x + 70.0 * x * x - 20.0 * x ** 3),
                140.0 * x ** 3 * (1.0 - x) ** 3,
                420.0 * x * x * (1.0 - x) ** 2 * (1.0 - 2.0 * x))
    raise InputError(f"rise: must be one of {', '.join(RISES)}, got {name!r}")


@dataclass(frozen=True)
class Shaper:
    """Impulse amplitudes ``amplitudes (k,)`` (summing to 1) at ``times (k,)`` [s] from 0."""

    amplitudes: tuple[float, ...]
    times: tuple[float, ...]

    @property
    def length(self) -> float:
        """Time [s] from the first impulse to the last."""
        return self.times[-1]

    def residual(self, frequency: float, damping: float = 0.0) -> float:
        """Residual vibration of a mode (``frequency`` [Hz], ``damping`` ratio) after the impulse
        sequence, relative to that of one unit impulse (Singer & Seering 1990, eq. 4)."""
        w = 2.0 * math.pi * frequency
        wd = w * math.sqrt(1.0 - damping ** 2)
        tn = self.times[-1]
        e = [a * math.exp(-damping * w * (tn - t)) for a, t in zip(self.amplitudes, self.times)]
        c = sum(ei * math.cos(wd * t) for ei, t in zip(e, self.times))
        s = sum(ei * math.sin(wd * t) for ei, t in zip(e, self.times))
        return math.hypot(c, s)


def shaper(kind: str, frequency: float, damping: float = 0.0) -> Shaper:
    """The ``kind`` shaper (ZV, ZVD or EI, see the module docstring) for a mode of ``frequency``
    [Hz] > 0 and ``damping`` ratio in [0, 1)."""
    if kind not in SHAPERS:
        raise InputError(f"shaper: must be one of {', '.join(SHAPERS)}, got {kind!r}")
    if not frequency > 0.0 or not math.isfinite(frequency):
        raise InputError(f"shaper frequency: must be > 0 Hz, got {frequency!r}")
    if not 0.0 <= damping < 1.0:
        raise InputError(f"shaper damping: must be in [0, 1), got {damping!r}")
    root = math.sqrt(1.0 - damping ** 2)
    Td = 1.0 / (frequency * root)
    K = math.exp(-damping * math.pi / root)
    if kind == "zv":
        return Shaper((1.0 / (1.0 + K), K / (1.0 + K)), (0.0, 0.5 * Td))
    if kind == "zvd":
        d = (1.0 + K) ** 2
        return Shaper((1.0 / d, 2.0 * K / d, K * K / d), (0.0, 0.5 * Td, Td))
    V = EI_TOLERANCE
    return Shaper(((1.0 + V) / 4.0, (1.0 - V) / 2.0, (1.0 + V) / 4.0), (0.0, 0.5 * Td, Td))


@dataclass(frozen=True)
class DriveLaw:
    """A hinge's rise: ``rise`` (a name of :data:`RISES`) over ``duration`` [s], optionally
    convolved with ``shaper`` (then the rise itself lasts ``duration - shaper.length``)."""

    rise: str
    duration: float
    shaper: Shaper | None = None

    def __post_init__(self):
        if self.rise not in RISES:
            raise InputError(f"rise: must be one of {', '.join(RISES)}, got {self.rise!r}")
        if self.shaper is not None and not self.base_duration > 0.0:
            raise InputError(f"duration: must exceed the shaper's length {self.shaper.length:.6g} s "
                             f"(a half or a whole period of the shaped mode), got {self.duration:.6g} s")

    @property
    def base_duration(self) -> float:
        """Duration [s] of each shifted copy of the rise."""
        return self.duration - (self.shaper.length if self.shaper is not None else 0.0)

    def __call__(self, t: float) -> tuple[float, float, float]:
        """``(s, ds/dt, d2s/dt2)`` at ``t`` [s]: the fraction of the travel done, its rate [1/s]
        and acceleration [1/s^2]."""
        Tb = self.base_duration
        pulses = ((1.0,), (0.0,)) if self.shaper is None else (self.shaper.amplitudes, self.shaper.times)
        s = v = a = 0.0
        for amp, t0 in zip(*pulses):
            si, vi, ai = rise(self.rise, (t - t0) / Tb)
            s += amp * si
            v += amp * vi / Tb
            a += amp * ai / (Tb * Tb)
        return s, v, a

    def breakpoints(self) -> tuple[float, ...]:
        """Times [s] where the law is not smooth: where a shifted rise starts or ends."""
        times = (0.0,) if self.shaper is None else self.shaper.times
        return tuple(sorted({float(t) for t0 in times for t in (t0, t0 + self.base_duration)}))
