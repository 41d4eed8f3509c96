"""Numba kernel of :meth:`petalsim.mbs.assembly.Assembly.corotations`: the rotations of
:func:`petalsim.mbs.rotation.rigid_fits` (equal weights) for several point sets in one call (the
per-step co-rotation of old Newton factors; in Python its small SVDs and covariances cost 0.25 ms
a step on the telescope's nine shells)."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, nogil=True)
def rigid_rotations_kernel(X, x, start, R):  # pragma: no cover - compiled
    """Per point set ``k`` (rows ``start[k]:start[k + 1]`` of ``X``, ``x (n, 3)``): into ``R[k]``
    the rotation of the least-squares rigid motion ``x ~ R X + t`` (Kabsch, a reflection
    excluded)."""
    H = np.empty((3, 3))
    D = np.eye(3)
    for s in range(start.size - 1):
        a, b = start[s], start[s + 1]
        cX = np.zeros(3)
        cx = np.zeros(3)
        for i in range(a, b):
            for c in range(3):
                cX[c] += X[i, c]
                cx[c] += x[i, c]
        for c in range(3):
            cX[c] /= b - a
            cx[c] /= b - a
        H[:, :] = 0.0
        for i in range(a, b):
            for p in range(3):
                dX = X[i, p] - cX[p]
                for q in range(3):
                    H[p, q] += dX * (x[i, q] - cx[q])
        U, _, Vt = np.linalg.svd(H)
        V = Vt.T
        D[2, 2] = 1.0 if np.linalg.det(V @ U.T) >= 0.0 else -1.0
        R[s] = V @ D @ U.T
