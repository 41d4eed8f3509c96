"""Numba kernels of the factor check in :func:`petalsim.solvers.factor_check.accurate` and of
PARDISO's symmetry test (:meth:`petalsim.solvers.pardiso.PardisoFactorization.refactor`)."""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, nogil=True)
def _worst_ratio(r, s):  # pragma: no cover - compiled
    """``max_i |r_i| / s_i`` (``s_i`` floored at 1e-300)."""
    worst = 0.0
    for i in range(r.size):
        q = abs(r[i]) / max(s[i], 1e-300)
        if q > worst:
            worst = q
    return worst


@njit(cache=True, fastmath=False, nogil=True)
def relative_residual(indptr, indices, data, x, b, csc):  # pragma: no cover - compiled
    """``max_i |(A x - b)_i| / ((|A| |x|)_i + |b_i|)`` for ``A`` in CSR (``csc`` False) or CSC
    arrays: ``A x`` and ``|A| |x|`` accumulated in one pass over the entries."""
    r, s = -b, np.abs(b)                 # A x - b and |A| |x| + |b|, accumulated below
    n_outer = indptr.size - 1
    if csc:                              # column j: rows indices[k]
        for j in range(n_outer):
            xv = x[j]
            ax = abs(xv)
            for k in range(indptr[j], indptr[j + 1]):
                i = indices[k]
                r[i] += data[k] * xv
                s[i] += abs(data[k]) * ax
    else:                                # row j: columns indices[k]
        for j in range(n_outer):
            rj, sj = r[j], s[j]
            for k in range(indptr[j], indptr[j + 1]):
                xv = x[indices[k]]
                rj += data[k] * xv
                sj += abs(data[k]) * abs(xv)
            r[j], s[j] = rj, sj
    return _worst_ratio(r, s)


@njit(cache=True, fastmath=False, nogil=True)
def relative_residual_upper(indptr, indices, data, x, b):  # pragma: no cover - compiled
    """:func:`relative_residual` of the symmetric matrix whose upper triangle (diagonal included)
    is the CSR ``indptr, indices, data``: each off-diagonal entry acts on both its row and its
    column."""
    n = b.size
    r, s = -b, np.abs(b)                 # A x - b and |A| |x| + |b|, accumulated below
    for i in range(n):
        for k in range(indptr[i], indptr[i + 1]):
            j = indices[k]
            a = data[k]
            r[i] += a * x[j]
            s[i] += abs(a) * abs(x[j])
            if j != i:
                r[j] += a * x[i]
                s[j] += abs(a) * abs(x[i])
    return _worst_ratio(r, s)


@njit(cache=True, fastmath=False, nogil=True)
def symmetric_upper(data, indptr, transposed, upper, rtol, atol_rel, skew, out):  # pragma: no cover - compiled
    """If every entry of a structurally symmetric CSR matrix equals its transposed one to
    ``rtol max(|a_ij|, |a_ji|) + atol_rel max|a|`` (round-off), or to that plus
    ``skew sqrt(m_i m_j)`` (``m_i`` the largest entry of row ``i``: the skew part measured in the
    matrix's own row scales, as in its symmetric equilibration), write the upper triangle of its
    symmetric part, ``(a_ij + a_ji) / 2`` for the entries ``upper`` (their positions in ``data``,
    in row order; ``transposed[k]`` is the position of entry ``k``'s transposed one) into
    ``out``. Returns 1 (symmetric to round-off), 2 (within ``skew`` only) or 0 at the first pair
    that differs more (``out`` then partly written). Every pair has one entry in the upper
    triangle: one pass over it checks them all."""
    n = indptr.size - 1
    big = 0.0
    row_max = np.zeros(n)
    row_of = np.empty(data.size, dtype=np.int64)
    for i in range(n):
        m = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            m = max(m, abs(data[k]))
            row_of[k] = i
        row_max[i] = m
        big = max(big, m)
    atol = atol_rel * big
    result = 1
    for i in range(upper.size):
        k = upper[i]
        kt = transposed[k]
        a, b = data[k], data[kt]
        tol = rtol * max(abs(a), abs(b)) + atol
        d = abs(a - b)
        if d > tol:
            if skew > 0.0 and d <= tol + skew * math.sqrt(row_max[row_of[k]] * row_max[row_of[kt]]):
                result = 2
            else:
                return 0
        out[i] = 0.5 * (a + b)
    return result
