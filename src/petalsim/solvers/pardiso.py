"""Sparse factors of the iteration matrix by Intel oneMKL PARDISO (optional: ``pip install
petalsim[pardiso]``, which brings ``pypardiso`` and ``mkl``), and the checks and fallbacks that
make them trustworthy (:func:`factorize_checked`).

PARDISO (Schenk and Gaertner 2004, Future Gener Comput Syst 20:475-487) orders the matrix by
METIS nested dissection, scales and permutes it by a maximum weighted matching (Duff and Koster;
so the zero multiplier block of the saddle-point matrix needs no equilibration of our own) and
factorizes supernodes with BLAS-3 on every thread it is given (its figures against SuperLU:
``benchmarks/README.md``).

Only PARDISO's C entry point is used (through ``ctypes``); ``pypardiso`` is needed just to find
the MKL runtime library. The symbolic analysis (ordering and fill) of a matrix whose pattern is
that of the previous factorization is reused (:meth:`PardisoFactorization.refactor`), as the
iteration matrix of a model keeps its pattern for the whole run.
"""
from __future__ import annotations

import ctypes

import numpy as np
import scipy.sparse as sp

from .. import threads
from .factor_check import SingularMatrixError, accurate
from .mkl_library import library
from .superlu import Factorization

_MTYPE_REAL_NONSYMMETRIC = 11
_MTYPE_REAL_SYMMETRIC_INDEFINITE = -2
#: a matrix whose entries all equal their transposed ones to this relative difference (the
#: round-off of sums in a different order) is factorized as symmetric: ``L D L^T`` of its
#: symmetric part
SYMMETRY_RTOL = 1e-12
#: ... or to this fraction of the matrix's largest entry (entries that cancel to near zero; the
#: rigid bodies' gyroscopic terms at small angular rates)
SYMMETRY_ATOL = 1e-14
#: symmetric matrices in a row before factors that went from ``L D L^T`` to ``L U`` (a matrix
#: that was not symmetric) go back, twice as many after each ``L D L^T`` that failed (6, 12, ...;
#: each change is a new analysis, ~4 factorizations)
SYMMETRIC_STREAK = 3
#: below this many rows PARDISO runs on one thread: a solve is then so short that a second
#: thread's start-up costs more than it saves (``benchmarks/README.md``, PARDISO threads)
SERIAL_ROWS = 1500
#: ... and a symmetric ``L D L^T`` below this many: its solves in a run come from memory, not the
#: cache (the residual in between evicts the factors), where two threads are faster from about
#: this size on (``benchmarks/README.md``, PARDISO threads)
SERIAL_ROWS_SYMMETRIC = 5000


def thread_count(n_rows: int, symmetric: bool = False) -> int:
    """PARDISO's threads for a matrix of ``n_rows`` rows (:func:`petalsim.threads.get_threads`
    from :data:`SERIAL_ROWS`, or :data:`SERIAL_ROWS_SYMMETRIC`, rows on). A factorization's
    solves run on the threads it ran on (MKL 2025 crashed refactorizing after a solve on fewer)."""
    return 1 if n_rows < (SERIAL_ROWS_SYMMETRIC if symmetric else SERIAL_ROWS) else threads.get_threads()


#: iterative refinement steps of a solve with factors whose pivots PARDISO had to perturb
REFINE_STEPS = 10


def _iparm(reproducible: bool, n_threads: int) -> np.ndarray:
    """PARDISO's integer settings (0-based here, 1-based in Intel's manual)."""
    ip = np.zeros(64, dtype=np.int32)
    ip[0] = 1      # settings given here, not the defaults
    ip[1] = 2      # METIS nested-dissection ordering
    ip[7] = 0      # no iterative refinement unless pivots were perturbed (Newton refines; see refactor)
    ip[9] = 13     # pivot perturbation 1e-13
    ip[10] = 1     # scaling ...
    ip[12] = 1     # ... and maximum weighted matching (saddle-point matrices)
    ip[17] = -1    # report the factors' nonzeros
    # conditional numerical reproducibility at this thread count: bit-identical repeated runs,
    # at twice the cost of a solve (without it the parallel solve's sums are ordered by timing)
    ip[33] = n_threads if reproducible else 0
    ip[34] = 1     # zero-based indices
    return ip


class PardisoError(RuntimeError):
    pass


class PardisoFactorization:
    """Factors of a square sparse matrix by PARDISO; ``solve(b)`` reuses them.

    Same interface as :class:`petalsim.solvers.superlu.Factorization` (``solve``, ``nnz``,
    ``settings``). The factors live in MKL's memory until the object is deleted.
    ``reproducible``: repeated solves with the same thread count give identical bits (PARDISO's
    conditional numerical reproducibility; solves cost about twice as much); without it they
    agree to round-off (~1e-15).

    ``symmetric`` ("auto"): a matrix that is symmetric to round-off (:data:`SYMMETRY_RTOL`; its
    pattern structurally symmetric with the whole diagonal stored) is factorized as symmetric
    indefinite, ``L D L^T`` with Bunch-Kaufman pivots inside the supernodes after the same
    matching and scaling (the iteration matrix of ANCF shells, rigid bodies and joints is the
    saddle-point matrix ``[[S, s J^T], [s J, 0]]`` with a symmetric ``S``): about half the
    factors' nonzeros, and solves that move half the bytes. With ``skew_tol`` > 0 (Newton matrices,
    :data:`petalsim.solvers.linalg.NEWTON_SKEW_TOL`) so is a matrix whose skew part is below
    ``skew_tol`` of its rows' largest entries (of a CSC matrix: its columns', the rows of the
    ``A^T`` it is given as; the same for a nearly symmetric matrix): its symmetric part is
    factorized (:attr:`approximate`). Anything else (a fast-spinning modal body's gyroscopic
    terms, a non-conservative force) gets ``L U``, decided again at every factorization.
    "never": always ``L U``.
    """

    settings = {"solver": "pardiso"}

    def __init__(self, A: sp.spmatrix, reproducible: bool = False, ordering: str = "metis",
                 symmetric: str = "auto", skew_tol: float = 0.0):
        self._pt = None
        #: the skew part, relative to the rows' largest entries, below which a matrix is factorized
        #: as the ``L D L^T`` of its symmetric part (0: symmetric to round-off only; see
        #: :data:`petalsim.solvers.linalg.NEWTON_SKEW_TOL` for Newton matrices)
        self.skew_tol = float(skew_tol)
        fn, set_threads, pt_type = library()
        self._fn, self._set_threads = fn, set_threads
        self._pt_ctype, self._pt = pt_type[0], np.zeros(64, dtype=pt_type[1])
        self.reproducible = bool(reproducible)
        #: "metis" (nested dissection) or "amd" (minimum degree: the fallback, factorize_checked)
        self.ordering = ordering
        if symmetric not in ("auto", "never"):
            raise ValueError(f"symmetric: must be 'auto' or 'never', got {symmetric!r}")
        self.symmetric_mode = symmetric
        #: True while the factors are the symmetric ``L D L^T`` (else ``L U``)
        self.symmetric = False
        #: True while they are those of the symmetric part of a matrix that is not symmetric to
        #: round-off (its skew part within :attr:`skew_tol`): an approximation of the matrix
        self.approximate = False
        self._mtype = _MTYPE_REAL_NONSYMMETRIC
        self._iparm = _iparm(reproducible, thread_count(A.shape[0]))
        self._iparm[1] = {"metis": 2, "amd": 0}[ordering]
        self._analysed = False
        self._threads = 0
        self._transposed = False
        self._pattern = None
        self._sym_maps = None
        self._streak = 0               # symmetric matrices in a row
        self._ldlt_failures = 0        # L D L^T factors redone as L U (factorize_checked)
        self.refactorizations = 0      # numeric refactorizations since the last analysis
        self.refactor(A)

    # the pattern arrays of the analysed matrix (a new pattern needs a new analysis)
    def _same_pattern(self, A, transposed) -> bool:
        if not self._analysed or self._pattern is None or transposed != self._transposed:
            return False
        indptr, indices = self._pattern
        return (A.indptr.shape == indptr.shape and A.indices.shape == indices.shape
                and np.array_equal(A.indptr, indptr) and np.array_equal(A.indices, indices))

    @staticmethod
    def _symmetry_maps(A):
        """For a pattern that is structurally symmetric with every diagonal entry stored:
        ``(transposed, upper, upper_indptr, upper_indices)``: each entry's transposed one's
        position, the positions of the upper triangle and its CSR pattern; else ``None``."""
        n = A.shape[0]
        indptr, indices = A.indptr, A.indices
        rows = np.repeat(np.arange(n, dtype=indices.dtype), np.diff(indptr))
        on_diagonal = indices == rows
        if np.count_nonzero(on_diagonal) != n:
            return None
        # entry k of the transposed pattern holds (1 + the position of its transposed entry)
        P = sp.csr_matrix((np.arange(1, indices.size + 1, dtype=float), indices, indptr), shape=(n, n))
        PT = P.T.tocsr()
        PT.sort_indices()
        if not (np.array_equal(PT.indptr, indptr) and np.array_equal(PT.indices, indices)):
            return None
        transposed = PT.data.astype(np.int64) - 1
        upper = np.flatnonzero(indices >= rows).astype(np.int64)
        counts = np.bincount(rows[upper], minlength=n)
        upper_indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
        return transposed, upper, upper_indptr, indices[upper].astype(np.int32)

    def _symmetric_data(self, data):
        """``(upper, skewed)``: the upper triangle of the symmetric part of ``data`` if the matrix
        is symmetric to round-off, or its skew part is below :attr:`skew_tol` in its row scales
        (``skewed`` True then), else ``(None, False)``."""
        if self._sym_maps is None:
            return None, False
        from ._residual_numba import symmetric_upper     # (numba is loaded at first use)
        transposed, upper, _, _ = self._sym_maps
        out = np.empty(upper.size)
        found = symmetric_upper(data, self._pattern[0], transposed, upper, SYMMETRY_RTOL, SYMMETRY_ATOL,
                                self.skew_tol, out)
        return (out, found == 2) if found else (None, False)

    def refactor(self, A: sp.spmatrix, symmetric: bool = True,
                 skew_tol: float | None = None) -> "PardisoFactorization":
        """Factorize ``A`` in place of the current factors (the symbolic analysis is kept when
        ``A`` has the pattern, and the symmetry, of the last matrix); returns ``self``.
        ``symmetric=False``: ``L U`` even if ``A`` is symmetric (the ``L D L^T`` of this matrix
        failed: :func:`factorize_checked`); the next ``L D L^T`` waits for twice as many
        symmetric matrices in a row as the last. ``skew_tol``: a new :attr:`skew_tol` (``None``:
        kept)."""
        if skew_tol is not None:
            self.skew_tol = float(skew_tol)
        # a CSC matrix is the CSR matrix of A^T: factorized as given, solved transposed
        transposed = sp.isspmatrix_csc(A)
        if not (transposed or sp.isspmatrix_csr(A)):
            A = A.tocsr()
        if not A.has_canonical_format:        # sorted, and duplicate entries summed
            A = A.copy()
            A.sum_duplicates()
        if not np.all(np.isfinite(A.data)):
            raise SingularMatrixError("iteration matrix has non-finite entries")
        self.n = A.shape[0]
        same = self._same_pattern(A, transposed)
        if not same:
            self._pattern = (A.indptr.copy(), A.indices.copy())
            self._sym_maps = self._symmetry_maps(A) if self.symmetric_mode == "auto" else None
        data = np.ascontiguousarray(A.data, dtype=float)
        if not symmetric:
            self._ldlt_failures += 1
            self._streak = 0
        upper, skewed = self._symmetric_data(data) if symmetric else (None, False)
        symmetric = upper is not None
        # back from L U to L D L^T (a new analysis) only after SYMMETRIC_STREAK symmetric
        # matrices in a row (doubled at each L D L^T that failed): a matrix whose skew part
        # hovers at round-off would flip every time
        self._streak = self._streak + 1 if symmetric else 0
        if (symmetric and same and not self.symmetric
                and self._streak < SYMMETRIC_STREAK * 2 ** min(self._ldlt_failures, 20)):
            symmetric, upper = False, None
        n_threads = thread_count(self.n, symmetric)
        same = same and symmetric == self.symmetric and n_threads == self._threads
        self.refactorizations = self.refactorizations + 1 if same else 0
        if not same:
            self._release()
            self._transposed = transposed
            self.symmetric = symmetric
            self._mtype = _MTYPE_REAL_SYMMETRIC_INDEFINITE if symmetric else _MTYPE_REAL_NONSYMMETRIC
            if symmetric:                   # symmetric: A^T = A, nothing to transpose
                self._iparm[11] = 0
                self._indptr, self._indices = self._sym_maps[2], self._sym_maps[3]
            else:                           # solve A^T x = b of the given rows
                self._iparm[11] = 2 if transposed else 0
                self._indptr = A.indptr.astype(np.int32)
                self._indices = A.indices.astype(np.int32)
            # Intel's settings for symmetric indefinite matrices: 1x1 and 2x2 Bunch-Kaufman
            # pivots, pivots below 1e-8 perturbed (and so refined); without the 2x2 pivots
            # an ill-conditioned matrix solved to 1e-5 with no pivot reported perturbed
            self._iparm[9] = 8 if symmetric else 13
            self._iparm[20] = 1 if symmetric else 0
            self._iparm[17] = -1            # report the factors' nonzeros (overwritten by each analysis)
        self._data = upper if symmetric else data
        self.approximate = bool(symmetric and skewed)
        if not same:
            self._threads = n_threads
        if self.reproducible:
            self._iparm[33] = self._threads
        self._args = self._constant_args()
        try:
            self._call(22 if same else 12, None)
        except PardisoError as exc:
            self._release()                 # a failed analysis may still hold MKL's memory
            raise SingularMatrixError(str(exc)) from None
        self._analysed = True
        self.perturbed_pivots = int(self._iparm[13])
        # perturbed pivots: refine every solve (up to REFINE_STEPS, stopping at round-off; the
        # error of a few perturbed pivots is of low rank and refines away fast)
        self._iparm[7] = REFINE_STEPS if self.perturbed_pivots else 0
        return self

    def _constant_args(self):
        """The pointers of a factorization's calls that do not change between solves (the
        handle, the matrix arrays, the settings), made once: a solve of a small matrix costs
        tens of microseconds, as much as building them."""
        P = ctypes.POINTER
        return dict(pt=self._pt.ctypes.data_as(P(self._pt_ctype)),
                    mtype=ctypes.byref(ctypes.c_int32(self._mtype)),
                    n=ctypes.byref(ctypes.c_int32(self.n)),
                    data=self._data.ctypes.data_as(P(ctypes.c_double)),
                    indptr=self._indptr.ctypes.data_as(P(ctypes.c_int32)),
                    indices=self._indices.ctypes.data_as(P(ctypes.c_int32)),
                    iparm=self._iparm.ctypes.data_as(P(ctypes.c_int32)),
                    one=ctypes.byref(ctypes.c_int32(1)), zero=ctypes.byref(ctypes.c_int32(0)))

    def _call(self, phase: int, b):
        P = ctypes.POINTER
        if b is None:
            b = x = np.zeros(1)
            nrhs = 1
        else:
            b = np.ascontiguousarray(b, dtype=float)
            x = np.empty_like(b)
            nrhs = 1 if b.ndim == 1 else b.shape[1]
        err = ctypes.c_int32(0)
        self._set_threads(self._threads)
        a = self._args
        self._fn(a["pt"], a["one"], a["one"], a["mtype"], ctypes.byref(ctypes.c_int32(phase)), a["n"],
                 a["data"], a["indptr"], a["indices"], None, ctypes.byref(ctypes.c_int32(nrhs)),
                 a["iparm"], a["zero"], b.ctypes.data_as(P(ctypes.c_double)),
                 x.ctypes.data_as(P(ctypes.c_double)), ctypes.byref(err))
        if err.value != 0:
            raise PardisoError(f"PARDISO phase {phase} failed with error {err.value}")
        return x

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``x`` with ``A x = b`` (a CSC ``A`` was given to PARDISO as the rows of ``A^T``, whose
        transposed system this solves)."""
        return self._call(33, b)

    def residual(self, b: np.ndarray, x: np.ndarray) -> float | None:
        """For ``L D L^T`` factors, the relative residual (as
        :func:`petalsim.solvers.factor_check.accurate`) of ``x`` against the symmetric matrix they factorize, which is a Newton
        matrix's symmetric part when its skew part was within :attr:`skew_tol`; ``None`` for
        ``L U`` factors (of the given matrix itself)."""
        if not self.symmetric:
            return None
        from ._residual_numba import relative_residual_upper     # (numba loaded at first use)
        return float(relative_residual_upper(self._indptr, self._indices, self._data, x, b))

    @property
    def nnz(self) -> int:
        """Nonzeros of the factors: ``L + U``, or ``L`` of a symmetric ``L D L^T``."""
        return int(self._iparm[17])

    def _release(self):
        """Free MKL's memory of the handle (if it holds any) with the settings it was made with."""
        if self._pt is not None and np.any(self._pt):
            self._call(-1, None)
            self._pt[:] = 0
        self._analysed = False

    def __del__(self):
        try:
            self._release()
        except Exception:                  # interpreter shutdown: MKL frees its memory anyway
            pass


#: largest max-norm residual (relative to |A| |x| + |b|) of PARDISO factors with perturbed pivots
PERTURBED_CHECK_TOL = 1e-10


def check_tolerance(fac: PardisoFactorization) -> float:
    """The residual factors must meet: those with perturbed pivots (refined by each solve) must
    be nearly exact, as residuals up to ~1e-4 slow Newton to a crawl."""
    return PERTURBED_CHECK_TOL if fac.perturbed_pivots else Factorization.check_tol


def _trusted(A, fac: PardisoFactorization) -> bool:
    return accurate(A, fac.solve, check_tolerance(fac), fac.residual)


def factorize_checked(A: sp.spmatrix, previous=None, reproducible: bool = False,
                      skew_tol: float = 0.0):
    """PARDISO's factors of ``A``, checked on a random right-hand side every time (a solve and
    two products), with the fallbacks in order: ``L D L^T`` factors that fail are redone as
    ``L U`` (``L D L^T`` pivots only inside supernodes); factors that still fail with METIS
    ordering (static pivoting can be wrong with no pivot reported perturbed) are redone with
    minimum-degree ordering (slower solves, so the next call tries METIS again), then by SuperLU
    (:class:`~petalsim.solvers.superlu.Factorization`). ``previous``: factors this call may
    reuse (their symbolic analysis, when they have METIS ordering and the same
    ``reproducible``)."""
    reuse = (isinstance(previous, PardisoFactorization) and previous.reproducible == reproducible
             and previous.ordering == "metis")
    fac = previous if reuse else None
    try:
        fac = previous.refactor(A, skew_tol=skew_tol) if reuse else \
            PardisoFactorization(A, reproducible, skew_tol=skew_tol)
        if _trusted(A, fac):
            return fac
    except SingularMatrixError:
        if fac is None or not fac.symmetric:      # as before L D L^T: the caller's to handle
            raise
    if fac.symmetric:
        try:
            fac = fac.refactor(A, symmetric=False)
            if _trusted(A, fac):
                return fac
        except SingularMatrixError:
            pass
    fac = PardisoFactorization(A, reproducible, ordering="amd", symmetric="never")
    if _trusted(A, fac):
        return fac
    return Factorization(A)
