"""Numba kernel of :func:`petalsim.fdst.metrics.surface_rms_stacked` (the same algebra as
:func:`petalsim.mbs.rotation.rigid_fits` followed by the normal deviations, one surface at a
time)."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, nogil=True)
def surface_rms_kernel(X, N, x, w, start):  # pragma: no cover - compiled
    """Per surface ``k`` (rows ``start[k]:start[k + 1]``): ``sqrt(sum w d^2 / sum w)``, ``d =
    (R^T (x - t) - X) . N`` with ``x ~ R X + t`` the weighted least-squares rigid fit (Kabsch)."""
    k = start.size - 1
    out = np.empty(k)
    H = np.empty((3, 3))
    D = np.eye(3)
    for s in range(k):
        a, b = start[s], start[s + 1]
        W = 0.0
        cX = np.zeros(3)
        cx = np.zeros(3)
        for i in range(a, b):
            W += w[i]
            for c in range(3):
                cX[c] += w[i] * X[i, c]
                cx[c] += w[i] * x[i, c]
        for c in range(3):
            cX[c] /= W
            cx[c] /= W
        H[:, :] = 0.0
        for i in range(a, b):
            wi = w[i] / W
            for p in range(3):
                dX = X[i, p] - cX[p]
                for q in range(3):
                    H[p, q] += wi * dX * (x[i, q] - cx[q])
        U, _, Vt = np.linalg.svd(H)
        V = Vt.T
        D[2, 2] = 1.0 if np.linalg.det(V @ U.T) >= 0.0 else -1.0
        R = V @ D @ U.T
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
