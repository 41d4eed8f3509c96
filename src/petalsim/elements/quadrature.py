"""Quadrature rules on the parent square [-1, 1]^2 and the interval [-1, 1]."""
from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=None)
def gauss_1d(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre points and weights on [-1, 1] (exact for degree 2n - 1)."""
    x, w = np.polynomial.legendre.leggauss(int(n))
    return x, w


def square_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Tensor-product Gauss rule: points ``xi (n*n, 2)`` and weights ``w (n*n,)`` on [-1, 1]^2."""
    x, w = gauss_1d(n)
    X, Y = np.meshgrid(x, x, indexing="ij")
    W = np.outer(w, w)
    return np.column_stack([X.ravel(), Y.ravel()]), W.ravel()
