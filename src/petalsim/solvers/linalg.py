"""The sparse factorization of the iteration matrix, by the linear solver chosen.

Solvers: ``"superlu"`` (:mod:`petalsim.solvers.superlu`, always installed) and ``"pardiso"``
(:mod:`petalsim.solvers.pardiso`, the optional ``petalsim[pardiso]``: METIS ordering, threaded,
reuses the symbolic analysis, checked factors with fallbacks); ``"auto"`` takes PARDISO when it
is installed. :func:`factorize` gives the factors of the one chosen, with the interface of
:class:`Factorization` (``solve``, ``nnz``, ``settings``).
"""
from __future__ import annotations

import scipy.sparse as sp

from ..errors import InputError
from . import mkl_library, pardiso
from .factor_check import SingularMatrixError
from .options import LINEAR_SOLVERS
from .superlu import Factorization

__all__ = ["LINEAR_SOLVERS", "NEWTON_SKEW_TOL", "Factorization", "SingularMatrixError", "factorize",
           "resolve_linear_solver"]


def resolve_linear_solver(name: str) -> str:
    """The solver ``name`` stands for on this installation (``"superlu"`` or ``"pardiso"``);
    :class:`~petalsim.errors.InputError` for an unknown name or a solver that is not installed."""
    if name not in LINEAR_SOLVERS:
        raise InputError(f"linear_solver: must be one of {', '.join(LINEAR_SOLVERS)}, got {name!r}")
    if name == "auto":
        return "pardiso" if mkl_library.available() else "superlu"
    if name == "pardiso" and not mkl_library.available():
        raise InputError("linear_solver: 'pardiso' needs the optional MKL PARDISO "
                         "(pip install 'petalsim[pardiso]'); 'superlu' always works")
    return name


#: the skew part (relative to the rows' largest entries; the columns' of the CSC Newton matrix,
#: the same for a nearly symmetric one) up to which PARDISO factorizes a Newton matrix as the
#: ``L D L^T`` of its symmetric part. Modified Newton needs an approximation of the Jacobian, not
#: the Jacobian: a small skew part in the matrix's own scales changes the contraction little
#: (a heuristic, not a bound: fresh factors of the symmetric part that fail, or contract slowly,
#: are redone as those of the matrix itself by the Newton iteration), while reused factors
#: already contract at 0.05-0.3. The elastic hinge's Newton matrices carry skew parts of
#: 1e-3..8.5e-3 in its hinge brackets' rows (the damper's ``c g (H q')^T`` term and the
#: brackets' inertial tangent), within this (its timings: ``benchmarks/README.md``).
NEWTON_SKEW_TOL = 3e-2


def factorize(A: sp.spmatrix, solver: str = "superlu", previous=None, reproducible: bool = False,
              skew_tol: float = 0.0):
    """Factors of ``A`` by ``solver`` (a resolved name, see :func:`resolve_linear_solver`).
    ``previous``: factors this call may overwrite (PARDISO then keeps their symbolic analysis
    when the pattern is the same). ``reproducible``: bit-identical repeated solves (SuperLU
    always; PARDISO at twice the solve cost). ``skew_tol``: factors of a matrix whose skew part
    is below this in its row scales may be those of its symmetric part (PARDISO's ``L D L^T``;
    :data:`NEWTON_SKEW_TOL` for Newton matrices, 0 where the solve must be exact). PARDISO's
    checks and fallbacks: :func:`petalsim.solvers.pardiso.factorize_checked`."""
    if solver == "pardiso":
        return pardiso.factorize_checked(A, previous, reproducible, skew_tol)
    return Factorization(A)
