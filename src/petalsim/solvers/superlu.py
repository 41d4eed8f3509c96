"""Sparse LU of the iteration matrix by SuperLU (``scipy.sparse.linalg.splu``).

Scaling: the matrix is equilibrated symmetrically first, ``D A D`` with ``D`` from two Ruiz
iterations (Ruiz 2001: ``d_i = 1 / sqrt(max |row i| max |column i|)``), which keeps the
structural symmetry the ordering relies on: the rows of the iteration matrix span many orders
of magnitude (membrane stiffness of thin shells against the inertia of small rigid bodies and
the scaled constraint rows), which spoils threshold pivoting.

Ordering: minimum degree on ``A + A^T`` with a small diagonal-pivot threshold (the matrix is
structurally symmetric), COLAMD with partial pivoting as the fallback (:data:`ATTEMPTS`).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .factor_check import SingularMatrixError, accurate

#: SuperLU settings tried in order: minimum degree on the pattern of ``A + A^T`` with a small
#: diagonal-pivot threshold, then the robust default (COLAMD, partial pivoting) if the first
#: fails or its solution is inaccurate.
ATTEMPTS = (dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=1e-3, options=dict(SymmetricMode=True)),
            dict(permc_spec="COLAMD"))


def equilibration(A: sp.csc_matrix, iterations: int = 2) -> np.ndarray:
    """Symmetric scaling ``d (n,)`` with ``diag(d) A diag(d)`` of rows and columns near unit
    max-norm (Ruiz 2001)."""
    d = np.ones(A.shape[0])
    B = abs(A).tocsc()
    for _ in range(iterations):
        S = sp.diags(d) @ B @ sp.diags(d)
        r = np.asarray(S.max(axis=1).todense()).ravel()
        c = np.asarray(S.max(axis=0).todense()).ravel()
        m = np.sqrt(r * c)
        d = d / np.sqrt(np.where(m > 0, m, 1.0))
    return d


class Factorization:
    """LU factors of a square sparse matrix; ``solve(b)`` reuses them.

    Scaling, orderings and pivoting: see the module docstring. Threshold pivoting (SuperLU picks the
    diagonal if it is within the threshold of the column maximum, else the maximum) handles the
    zero multiplier block of the saddle-point matrix. Each factorization is checked once on a
    random right-hand side (relative residual below ``check_tol`` in the max norm, scaled by
    ``|A| |x|``); an inaccurate one falls back to the next setting.
    """

    check_tol = 1e-4
    #: the factors are of the matrix itself (PARDISO's may be of its symmetric part)
    approximate = False

    def __init__(self, A: sp.spmatrix):
        A = A.tocsc() if not sp.isspmatrix_csc(A) else A
        if not np.all(np.isfinite(A.data)):
            raise SingularMatrixError("iteration matrix has non-finite entries")
        self.n = A.shape[0]
        self.d = d = equilibration(A)
        A = sp.csc_matrix((A.data * d[A.indices] * np.repeat(d, np.diff(A.indptr)), A.indices, A.indptr),
                          shape=A.shape)
        last = None
        for i, kw in enumerate(ATTEMPTS):
            try:
                lu = spla.splu(A, **kw)
            except RuntimeError as exc:          # "Factor is exactly singular"
                last = exc
                continue
            self._lu, self.settings = lu, kw
            if i == len(ATTEMPTS) - 1 or accurate(A, self._solve_scaled, self.check_tol):
                return
        raise SingularMatrixError(str(last)) from None

    def _solve_scaled(self, b: np.ndarray) -> np.ndarray:
        return self._lu.solve(b)

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``x`` with ``A x = b`` (the original, unscaled ``A``)."""
        return self.d * self._solve_scaled(self.d * b)

    @property
    def nnz(self) -> int:
        """Nonzeros of the factors ``L + U``."""
        return int(self._lu.L.nnz + self._lu.U.nnz)
