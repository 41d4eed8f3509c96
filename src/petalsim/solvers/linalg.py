"""Sparse LU of the iteration matrix (SuperLU via ``scipy.sparse.linalg.splu``).

Scaling. The rows of the iteration matrix span 16 orders of magnitude (membrane stiffness of
the shells against the inertia of small rigid brackets and the scaled constraint rows), which
spoils threshold pivoting: unscaled, SuperLU's factors of the F-DST telescope left per-row
residuals of 1e-3 (minimum degree) to 0.3 (COLAMD), and Newton converged linearly. The matrix is
equilibrated symmetrically first, ``D A D`` with ``D`` from two Ruiz iterations (Ruiz 2001:
``d_i = 1 / sqrt(max |row i| max |column i|)``), which keeps the structural symmetry the
ordering relies on; the per-row residuals are then 1e-9..1e-6.

Ordering. Minimum degree on ``A + A^T`` with a small diagonal-pivot threshold (the matrix is
structurally symmetric), COLAMD with partial pivoting as the fallback. A METIS nested-dissection
ordering was tried (``pymetis``, the matrix permuted beforehand and SuperLU told to keep the
order): its fill is 30-50% lower, but SuperLU's factorization in a given order was 10-20 times
slower on the saddle-point matrices of the telescope, so it is not used.

Solvers. ``"superlu"`` (this module, always installed) and ``"pardiso"``
(:mod:`petalsim.solvers.pardiso`, the optional ``petalsim[pardiso]``: METIS ordering, threaded,
reuses the symbolic analysis); ``"auto"`` takes PARDISO when it is installed. :func:`factorize`
gives the factors of the one chosen, with the interface of :class:`Factorization`.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


class SingularMatrixError(RuntimeError):
    """The iteration matrix could not be factorized (exactly singular or non-finite)."""


#: the linear solvers by name ("auto": PARDISO when installed, else SuperLU)
LINEAR_SOLVERS = ("auto", "superlu", "pardiso")


def resolve_linear_solver(name: str) -> str:
    """The solver ``name`` stands for on this installation (``"superlu"`` or ``"pardiso"``);
    :class:`~petalsim.errors.InputError` for an unknown name or a solver that is not installed."""
    from ..errors import InputError
    from . import pardiso
    if name not in LINEAR_SOLVERS:
        raise InputError(f"linear_solver: must be one of {', '.join(LINEAR_SOLVERS)}, got {name!r}")
    if name == "auto":
        return "pardiso" if pardiso.available() else "superlu"
    if name == "pardiso" and not pardiso.available():
        raise InputError("linear_solver: 'pardiso' needs the optional MKL PARDISO "
                         "(pip install 'petalsim[pardiso]'); 'superlu' always works")
    return name


#: largest max-norm residual (relative to |A| |x| + |b|) of PARDISO factors with perturbed pivots
PERTURBED_CHECK_TOL = 1e-10


#: the skew part (relative to the rows' largest entries; the columns' of the CSC Newton matrix,
#: the same for a nearly symmetric one) up to which PARDISO factorizes a Newton matrix as the
#: ``L D L^T`` of its symmetric part. Modified Newton needs an approximation of the Jacobian, not
#: the Jacobian: a small skew part in the matrix's own scales changes the contraction little
#: (a heuristic, not a bound: fresh factors of the symmetric part that fail, or contract slowly,
#: are redone as those of the matrix itself, ``Integrator._fresh``), while reused factors already
#: contract at 0.05-0.3. The elastic
#: hinge's Newton matrices carry skew parts of 1e-3..8.5e-3 in its hinge brackets' rows (the
#: damper's ``c g (H q')^T`` term and the brackets' inertial tangent): as ``L D L^T`` on two
#: threads the deployment took the same Newton iterations and 24-32% less wall time
#: (``benchmarks/README.md``), the factors being half the size and the solves memory bound.
NEWTON_SKEW_TOL = 3e-2


def factorize(A: sp.spmatrix, solver: str = "superlu", previous=None, reproducible: bool = False,
              skew_tol: float = 0.0):
    """Factors of ``A`` by ``solver`` (a resolved name, see :func:`resolve_linear_solver`).
    ``previous``: factors this call may overwrite (PARDISO then keeps their symbolic analysis
    when the pattern is the same). ``reproducible``: bit-identical repeated solves (SuperLU
    always; PARDISO at twice the solve cost). ``skew_tol``: factors of a matrix whose skew part
    is below this in its row scales may be those of its symmetric part (PARDISO's ``L D L^T``;
    :data:`NEWTON_SKEW_TOL` for Newton matrices, 0 where the solve must be exact).

    PARDISO factorizes a matrix that is symmetric to round-off as ``L D L^T``
    (:class:`~petalsim.solvers.pardiso.PardisoFactorization`); factors that fail the check below
    are redone as ``L U`` first. PARDISO's factors are checked on a random right-hand side every
    time (a solve and two products, ~10% of a refactorization): with METIS ordering and static
    pivoting its solution of the telescope's first Newton matrices (steps of 0.2-0.7 ms at t = 0)
    was wrong by 70%, with no pivot reported perturbed. Factors that fail are redone with PARDISO's minimum-degree
    ordering (accurate there, to 5e-16, at 2/3 the cost of METIS's analysis, but 1.5-4x slower
    solves, so the next factorization tries METIS again), then by SuperLU (7x the cost)."""
    if solver == "pardiso":
        from .pardiso import PardisoFactorization
        reuse = (isinstance(previous, PardisoFactorization) and previous.reproducible == reproducible
                 and previous.ordering == "metis")
        fac = previous if reuse else None
        try:
            if reuse:
                previous.skew_tol = skew_tol
                fac = previous.refactor(A)
            else:
                fac = PardisoFactorization(A, reproducible, skew_tol=skew_tol)
            if _accurate(A, fac.solve, _tolerance(fac), fac.residual):
                return fac
        except SingularMatrixError:
            if fac is None or not fac.symmetric:      # as before L D L^T: the caller's to handle
                raise
        if fac.symmetric:
            # L D L^T pivots only inside supernodes: a perturbed one left residuals of 6e-3
            # (coarse telescope, 0.2 s into the deployment) where L U was exact
            try:
                fac = fac.refactor(A, symmetric=False)
                if _accurate(A, fac.solve, _tolerance(fac), fac.residual):
                    return fac
            except SingularMatrixError:
                pass
        fac = PardisoFactorization(A, reproducible, ordering="amd", symmetric="never")
        if _accurate(A, fac.solve, _tolerance(fac), fac.residual):
            return fac
    return Factorization(A)


def _tolerance(fac) -> float:
    """Residual a factorization must meet: perturbed pivots leave residuals up to ~1e-4 that slow
    Newton to a crawl (step cuts on a coarse telescope), so such factors (refined by each solve,
    see :mod:`petalsim.solvers.pardiso`) must be nearly exact."""
    return PERTURBED_CHECK_TOL if fac.perturbed_pivots else Factorization.check_tol


def _accurate(A, solve, tol, residual=None) -> bool:
    """Max-norm residual of ``solve`` (``b -> x`` with ``A x = b``) on a random right-hand side,
    relative to ``|A| |x| + |b|``, at most ``tol``. ``residual(b, x)``: the factors' own residual
    where it is not ``A``'s (PARDISO's ``L D L^T`` of a Newton matrix's symmetric part, see
    :data:`NEWTON_SKEW_TOL`; ``None`` otherwise): the check is of the factorization (its
    pivots), and the skew part it leaves out is the Newton iteration's approximation."""
    b = _check_rhs(A.shape[0])
    x = solve(b)
    if not np.all(np.isfinite(x)):
        return False
    worst = residual(b, x) if residual is not None else None
    if worst is not None:
        return bool(worst <= tol)
    if sp.isspmatrix_csr(A) or sp.isspmatrix_csc(A):
        # A x and |A| |x| in one compiled pass over the entries (every PARDISO factorization is
        # checked: in SciPy, abs(A) and two products cost 60% of the check, 18% of a plate's
        # refactorization)
        from ._residual_numba import relative_residual
        return bool(relative_residual(A.indptr, A.indices, A.data, x, b, sp.isspmatrix_csc(A)) <= tol)
    scale = abs(A) @ np.abs(x) + np.abs(b)
    return bool(np.max(np.abs(A @ x - b) / np.maximum(scale, 1e-300)) <= tol)


_RHS: dict = {}


def _check_rhs(n: int) -> np.ndarray:
    """The check's random right-hand side of size ``n`` (the same every time, made once)."""
    b = _RHS.get(n)
    if b is None:
        b = _RHS[n] = np.random.default_rng(12345).standard_normal(n)
        b.flags.writeable = False
    return b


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
            if i == len(ATTEMPTS) - 1 or _accurate(A, self._solve_scaled, self.check_tol):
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

