"""Numba kernel of :func:`petalsim.fdst.metrics.surface_rms_stacked` (the same algebra as
:func:`petalsim.mbs.rotation.rigid_fits` followed by the normal deviations, one surface at a
time)."""
from __future__ import annotations

import numpy as np
from numba import njit

from ..mbs._corotation_numba import kabsch_fit


@njit(cache=True, fastmath=False, nogil=True)
def surface_rms_kernel(X, N, x, w, start):  # pragma: no cover - compiled
    """Per surface ``k`` (rows ``start[k]:start[k + 1]``): ``sqrt(sum w d^2 / sum w)``, ``d =
    (R^T (x - t) - X) . N`` with ``x ~ R X + t`` the weighted least-squares rigid fit (Kabsch)."""
    k = start.size - 1
    out = np.empty(k)
    for s in range(k):
        a, b = start[s], start[s + 1]
        R, cX, cx, W = kabsch_fit(X, x, w, a, b)
        t = cx - R @ cX
        acc = 0.0
        for i in range(a, b):
            dev = 0.0
            for c in range(3):                   # (R^T (x - t))_c - X_c, along N
                r = 0.0
                for m in range(3):
                    r += R[m, c] * (x[i, m] - t[m])
                dev += (r - X[i, c]) * N[i, c]
            acc += w[i] * dev * dev
        out[s] = np.sqrt(acc / W)
    return out


@njit(cache=True, fastmath=False, nogil=True)
def weighted_rms_kernel(d, w, xy, remove_ptt):  # pragma: no cover - compiled
    """``sqrt(sum w r^2 / sum w)`` with ``r = d``, or with ``remove_ptt`` the residual of the
    weighted least-squares ``a + b x + c y`` (3 x 3 normal equations about the weighted centroid,
    then a second pass for the residual itself: no cancellation when the plane explains most of
    ``d``)."""
    n = d.size
    W = 0.0
    mx = my = md = 0.0
    for i in range(n):
        W += w[i]
        md += w[i] * d[i]
        if remove_ptt:
            mx += w[i] * xy[i, 0]
            my += w[i] * xy[i, 1]
    md /= W
    if not remove_ptt:
        acc = 0.0
        for i in range(n):
            acc += w[i] * d[i] * d[i]
        return np.sqrt(acc / W)
    mx /= W
    my /= W
    sxx = sxy = syy = sxd = syd = 0.0
    for i in range(n):
        x, y, r = xy[i, 0] - mx, xy[i, 1] - my, d[i] - md
        sxx += w[i] * x * x
        sxy += w[i] * x * y
        syy += w[i] * y * y
        sxd += w[i] * x * r
        syd += w[i] * y * r
    det = sxx * syy - sxy * sxy
    b = (syy * sxd - sxy * syd) / det
    c = (sxx * syd - sxy * sxd) / det
    acc = 0.0
    for i in range(n):
        r = d[i] - md - b * (xy[i, 0] - mx) - c * (xy[i, 1] - my)
        acc += w[i] * r * r
    return np.sqrt(acc / W)


@njit(cache=True, fastmath=False, nogil=True)
def quadrature_positions_kernel(qc, ecoef, shape, out):  # pragma: no cover - compiled
    """Current quadrature points ``out (n_el * n_qp, 3)`` of stacked surface rules: ``shape
    (n_el, n_qp, 12)`` value rows, ``ecoef (n_el, 12)`` rows of ``qc (n_coef, 3)``."""
    n_el, nq, nk = shape.shape
    for e in range(n_el):
        for q in range(nq):
            s0 = s1 = s2 = 0.0
            for k in range(nk):
                wk = shape[e, q, k]
                row = ecoef[e, k]
                s0 += wk * qc[row, 0]
                s1 += wk * qc[row, 1]
                s2 += wk * qc[row, 2]
            i = e * nq + q
            out[i, 0], out[i, 1], out[i, 2] = s0, s1, s2


@njit(cache=True, fastmath=False, nogil=True)
def states_surfaces_kernel(QC, ecoef, shape, X, N, w, start, x_out, rms_out):  # pragma: no cover - compiled
    """For each state ``k`` of ``QC (n_states, n_coef, 3)``: its quadrature points ``x_out[k]``
    (:func:`quadrature_positions_kernel`) and their surfaces' RMS ``rms_out[k]``
    (:func:`surface_rms_kernel`): a group of output states in one call per thread."""
    for k in range(QC.shape[0]):
        quadrature_positions_kernel(QC[k], ecoef, shape, x_out[k])
        rms_out[k] = surface_rms_kernel(X, N, x_out[k], w, start)
