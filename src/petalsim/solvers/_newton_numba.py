"""Numba kernels of the Newton iteration (:mod:`petalsim.solvers.newton`, :mod:`petalsim.solvers.corotation`)."""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True, fastmath=False, nogil=True)
def rotate_blocks(x, starts, stops, R, transpose):  # pragma: no cover - compiled
    """In place, every 3-vector of ``x[starts[k]:stops[k]]`` times ``R[k]`` (``transpose``:
    times ``R[k]^T``), as rows: ``y <- y R`` or ``y <- y R^T`` (the co-rotated Newton solve's
    ``Q^T rhs`` and ``Q x``; one call instead of two NumPy products per shell and iteration)."""
    for k in range(starts.size):
        for p in range(starts[k], stops[k], 3):
            y0, y1, y2 = x[p], x[p + 1], x[p + 2]
            for c in range(3):
                if transpose:
                    x[p + c] = y0 * R[k, c, 0] + y1 * R[k, c, 1] + y2 * R[k, c, 2]
                else:
                    x[p + c] = y0 * R[k, 0, c] + y1 * R[k, 1, c] + y2 * R[k, 2, c]


@njit(cache=True, fastmath=False, nogil=True, error_model="numpy")
def weighted_max(dq, q, scale, tol):  # pragma: no cover - compiled
    """``max_i |dq_i| / (tol max(scale_i, |q_i|))``: the Newton increment's norm in units of
    its tolerance (one pass instead of four NumPy temporaries); ``inf`` where an increment or a
    coordinate is not finite or a weight is zero."""
    worst = 0.0
    for i in range(dq.size):
        qi = q[i]
        if qi != qi:
            return math.inf
        w = tol * max(scale[i], abs(qi))
        e = abs(dq[i]) / w if w > 0.0 else (0.0 if dq[i] == 0.0 else math.inf)
        if e != e:
            return math.inf
        if e > worst:
            worst = e
    return worst
