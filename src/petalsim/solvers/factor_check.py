"""Whether sparse factors can be trusted: the residual of one solve on a fixed random
right-hand side, and :class:`SingularMatrixError` for factors that could not be made."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class SingularMatrixError(RuntimeError):
    """The iteration matrix could not be factorized (exactly singular or non-finite)."""


def accurate(A, solve, tol, residual=None) -> bool:
    """Max-norm residual of ``solve`` (``b -> x`` with ``A x = b``) on a random right-hand side,
    relative to ``|A| |x| + |b|``, at most ``tol``. ``residual(b, x)``: the factors' own residual
    where it is not ``A``'s (PARDISO's ``L D L^T`` of a Newton matrix's symmetric part, see
    :data:`petalsim.solvers.linalg.NEWTON_SKEW_TOL`; ``None`` otherwise): the check is of the
    factorization (its pivots), and the skew part it leaves out is the Newton iteration's
    approximation."""
    b = check_rhs(A.shape[0])
    x = solve(b)
    if not np.all(np.isfinite(x)):
        return False
    worst = residual(b, x) if residual is not None else None
    if worst is not None:
        return bool(worst <= tol)
    if sp.isspmatrix_csr(A) or sp.isspmatrix_csc(A):
        # A x and |A| |x| in one compiled pass over the entries (numba is loaded at first use)
        from ._residual_numba import relative_residual
        return bool(relative_residual(A.indptr, A.indices, A.data, x, b, sp.isspmatrix_csc(A)) <= tol)
    scale = abs(A) @ np.abs(x) + np.abs(b)
    return bool(np.max(np.abs(A @ x - b) / np.maximum(scale, 1e-300)) <= tol)


_RHS: dict = {}


def check_rhs(n: int) -> np.ndarray:
    """The check's random right-hand side of size ``n`` (the same every time, made once)."""
    b = _RHS.get(n)
    if b is None:
        b = _RHS[n] = np.random.default_rng(12345).standard_normal(n)
        b.flags.writeable = False
    return b
