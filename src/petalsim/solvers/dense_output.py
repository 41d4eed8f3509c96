"""Dense output: the state inside a step, for outputs between the ends of error-controlled
steps."""
from __future__ import annotations

from .record import State


def interpolate_state(a: State, b: State, t: float) -> State:
    """The state at ``t`` inside the step from ``a`` to ``b``: cubic Hermite interpolation of
    ``q`` from ``q, q'`` at both ends and of ``q'`` from ``q', q''`` (both exact for cubics, local
    error ``h^4 / 384`` times the fourth derivative, below the scheme's ``O(h^3)`` per step), ``q''``,
    the scheme's ``a`` and the multipliers linear. The interpolant meets the constraints to the
    same order (the outputs it feeds are not projected)."""
    h = b.t - a.t
    s = (t - a.t) / h
    h00, h10 = (1.0 + 2.0 * s) * (1.0 - s) ** 2, s * (1.0 - s) ** 2
    h01, h11 = s * s * (3.0 - 2.0 * s), s * s * (s - 1.0)
    q = h00 * a.q + (h10 * h) * a.v + h01 * b.q + (h11 * h) * b.v
    v = h00 * a.v + (h10 * h) * a.acc + h01 * b.v + (h11 * h) * b.acc
    return State(float(t), q, v, (1.0 - s) * a.acc + s * b.acc, (1.0 - s) * a.a + s * b.a,
                 (1.0 - s) * a.lam + s * b.lam)
