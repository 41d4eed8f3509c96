"""Natural modes of a constrained multibody system linearized about a state.

About a state ``(t, q, v, a, lambda)`` the equations of motion
``M(q) q'' + Phi_q^T lambda - Q(q, q', t) = 0`` with the constraints ``Phi(q, t) = 0`` give for
small motions ``dq`` (velocity-dependent terms dropped: undamped modes)

    M dq'' + K_t dq + Phi_q^T dlambda = 0,     Phi_q dq = 0,

``K_t`` the tangent of the residual at that state: the shells' tangent stiffness including
the geometric stiffness of their current stresses, the springs, the constraint forces'
``lambda^T Phi_qq`` and the rigid bodies' inertial terms (symmetrized). Drives act as they do
at that state: an active servo or latch constraint locks its joint, a spring adds its stiffness.
The modes are the solutions ``dq = phi sin(omega t)`` in the null space of ``Phi_q``:

    [K_t  Phi_q^T] [phi]           [M  0] [phi]
    [Phi_q    0  ] [mu ]  = omega^2 [0  0] [mu ]

solved by shift-invert Lanczos (ARPACK through ``scipy.sparse.linalg.eigsh``) with a small
negative shift (the pencil is singular on rigid-body modes; the infinite eigenvalues of the
multiplier block map to zero and never appear), or densely on the null space of ``Phi_q`` for a
small system. Mode shapes are mass normalized (``phi^T M phi = 1``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import InputError
from ..solvers.linalg import Factorization

#: below this many coordinates + multipliers the modes are computed densely
DENSE_LIMIT = 1500


@dataclass(frozen=True)
class Modes:
    """``omega2 (k,)`` [rad^2/s^2] ascending, ``frequency (k,)`` [Hz] (negative for a negative
    ``omega2``: an unstable direction), ``shapes (n, k)`` mass-normalized coordinate vectors and
    the ``mass`` matrix ``(n, n)`` they are normalized with."""

    omega2: np.ndarray
    shapes: np.ndarray
    mass: sp.csr_matrix

    @property
    def frequency(self) -> np.ndarray:
        return np.sign(self.omega2) * np.sqrt(np.abs(self.omega2)) / (2.0 * np.pi)

    def participation(self, slices) -> np.ndarray:
        """Kinetic-energy share ``(k, len(slices))`` of each mode in each coordinate slice (one
        per body: the mass matrix is block diagonal by body, so the shares over all bodies sum
        to 1)."""
        out = np.zeros((self.shapes.shape[1], len(slices)))
        for i, sl in enumerate(slices):
            phi = self.shapes[sl]
            out[:, i] = np.einsum("ik,ik->k", phi, self.mass[sl, sl] @ phi)
        return out


def linearized_matrices(problem, t, q, v=None, a=None, lam=None):
    """``K (n, n)`` (symmetrized tangent), ``M (n, n)`` and the active constraint Jacobian
    ``G (m_active, n)`` of a compiled system at a state (velocities and accelerations default to
    zero, multipliers to zero)."""
    n, m = problem.n, problem.m
    q = np.asarray(q, float)
    v = np.zeros(n) if v is None else np.asarray(v, float)
    a = np.zeros(n) if a is None else np.asarray(a, float)
    lam = np.zeros(m) if lam is None else np.asarray(lam, float)
    A = sp.csr_matrix(problem.iteration_matrix(t, q, v, a, lam, 0.0, 0.0, 1.0, 1.0))
    B = sp.csr_matrix(problem.iteration_matrix(t, q, v, a, lam, 1.0, 0.0, 0.0, 0.0))
    K = A[:n, :n]
    K = (0.5 * (K + K.T)).tocsr()
    M = B[:n, :n].tocsr()
    active = ~np.asarray(problem.inactive_rows(), bool)
    G = A[n:, :n].tocsr()[np.flatnonzero(active)]
    return K, M, G


def natural_modes(problem, q, count: int = 6, *, t: float = 0.0, v=None, a=None, lam=None,
                  shift: float | None = None, dense: bool | None = None) -> Modes:
    """The lowest ``count`` modes of a compiled system (``system.compile()``) about the state
    ``(t, q, v, a, lam)`` (see the module docstring).

    ``shift`` [rad^2/s^2] < 0: the shift-invert point (default ``-(2 pi 0.01 Hz)^2``: the
    pencil is singular on rigid-body modes, ``K - shift M`` is not; the factorization is
    equilibrated, see :mod:`petalsim.solvers.linalg`); ``dense``: force (True) or forbid (False) the dense solver
    (default: dense below :data:`DENSE_LIMIT` unknowns)."""
    K, M, G = linearized_matrices(problem, t, q, v, a, lam)
    n, m = K.shape[0], G.shape[0]
    dof = n - m
    if not isinstance(count, (int, np.integer)) or not 1 <= count <= max(dof - 1, 1):
        raise InputError(f"count: must be a whole number in 1..{max(dof - 1, 1)} (the system has "
                         f"{dof} degrees of freedom), got {count!r}")
    if dense is None:
        dense = n + m <= DENSE_LIMIT
    w2, phi = (_dense(K, M, G, count) if dense else _sparse(K, M, G, count, shift))
    order = np.argsort(w2)
    w2, phi = w2[order], phi[:, order]
    norms = np.sqrt(np.abs(np.einsum("ik,ik->k", phi, M @ phi)))
    return Modes(w2, phi / norms, M)


def _dense(K, M, G, count):
    N = sla.null_space(G.toarray()) if G.shape[0] else np.eye(K.shape[0])
    Kr = N.T @ (K @ N)
    Mr = N.T @ (M @ N)
    w2, y = sla.eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T), subset_by_index=(0, count - 1))
    return w2, N @ y


def _sparse(K, M, G, count, shift):
    n, m = K.shape[0], G.shape[0]
    A = sp.bmat([[K, G.T], [G, None]], format="csc")
    B = sp.bmat([[M, None], [None, sp.csr_matrix((m, m))]], format="csc")
    if shift is None:
        shift = -(2.0 * np.pi * 0.01) ** 2
    fac = Factorization((A - shift * B).tocsc())
    op = spla.LinearOperator(A.shape, matvec=fac.solve, dtype=float)
    ncv = min(n + m - 1, max(2 * count + 1, count + 20))
    w2, phi = spla.eigsh(A, k=count, M=B, sigma=shift, which="LM", OPinv=op, ncv=ncv, tol=1e-10)
    return w2, phi[:n]
