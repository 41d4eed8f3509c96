"""Numba kernel of :meth:`petalsim.mbs.corotation.ShellCorotation.corotations`: the rotations of
:func:`petalsim.mbs.rotation.rigid_fits` (equal weights) for several point sets in one call (the
per-step co-rotation of old Newton factors: one compiled pass instead of a small SVD and
covariance per shell in Python)."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, nogil=True)
def kabsch_fit(X, x, w, a, b):  # pragma: no cover - compiled
    """The weighted least-squares rigid motion ``x ~ R X + t`` of rows ``a:b`` of ``X``, ``x
    (n, 3)`` with weights ``w (n,)`` (Kabsch, a reflection excluded): ``(R, cX, cx, W)``, ``t =
    cx - R cX``, ``W`` the weights' sum (the algebra of :func:`petalsim.mbs.rotation.rigid_fits`)."""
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
    H = np.zeros((3, 3))
    for i in range(a, b):
        wi = w[i] / W
        for p in range(3):
            dX = X[i, p] - cX[p]
            for q in range(3):
                H[p, q] += wi * dX * (x[i, q] - cx[q])
    U, _, Vt = np.linalg.svd(H)
    V = Vt.T
    D = np.eye(3)
    D[2, 2] = 1.0 if np.linalg.det(V @ U.T) >= 0.0 else -1.0
    return V @ D @ U.T, cX, cx, W


@njit(cache=True, fastmath=False, nogil=True)
def rigid_rotations_kernel(X, x, start, R):  # pragma: no cover - compiled
    """Per point set ``k`` (rows ``start[k]:start[k + 1]`` of ``X``, ``x (n, 3)``): into ``R[k]``
    the rotation of the least-squares rigid motion ``x ~ R X + t`` (:func:`kabsch_fit`, equal
    weights)."""
    w = np.ones(X.shape[0])
    for s in range(start.size - 1):
        R[s] = kabsch_fit(X, x, w, start[s], start[s + 1])[0]

