"""Numba kernel of the factor check in :func:`petalsim.solvers.linalg._accurate`."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, nogil=True)
def relative_residual(indptr, indices, data, x, b, csc):  # pragma: no cover - compiled
    """``max_i |(A x - b)_i| / ((|A| |x|)_i + |b_i|)`` for ``A`` in CSR (``csc`` False) or CSC
    arrays: ``A x`` and ``|A| |x|`` accumulated in one pass over the entries."""
    n = b.size
    r = np.empty(n)
    s = np.empty(n)
    for i in range(n):
        r[i] = -b[i]
        s[i] = abs(b[i])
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
    worst = 0.0
    for i in range(n):
        q = abs(r[i]) / max(s[i], 1e-300)
        if q > worst:
            worst = q
    return worst
