"""Old Newton factors solved in the bases of the shells rotated since the factorization.

An ANCF shell's coordinates are all global vectors (positions and slopes) and its internal
forces are objective, so a rigid rotation ``R`` of the shell turns its block of the iteration
matrix into ``T S_t T^T``, ``T = I (x) R`` (its mass matrix is invariant). With old factors each
shell's rotation since the factorization (a least-squares fit of its nodes, the problem's
:meth:`~petalsim.solvers.problem.Problem.corotations`) is applied to the solve,
``dx = Q S_old^-1 Q^T rhs`` with ``Q`` the shells' ``T`` (identity on the other coordinates and
the multipliers); the constraint couplings then carry the only mismatch, of the order of the
rotation since the factorization.

A common translation of all bodies is then no longer corrected exactly by each increment. For a
free-floating model (its residual and constraints invariant under a translation, checked once
per run) each co-rotated increment is given the common translation that makes its summed
translational rows exact, ``t^T M dq = -c t^T r``, which conserves the linear momentum to
round-off as plain factors do.
"""
from __future__ import annotations

import numpy as np

from ._newton_numba import rotate_blocks
from .problem import Problem

#: rotations closer to the identity than this (``3 - trace R``) are left out of the solve
IDENTITY_TOL = 1e-14


class Corotation:
    """The co-rotation of one set of factors: the configuration they were made at and, for a
    free-floating model, the translation that keeps the momentum balance exact."""

    def __init__(self, problem: Problem, enabled: bool, length: float):
        self.p = problem
        self.enabled = enabled
        self._length = length
        self.reference = None            # the problem's corotation_reference at the factors
        self._translations = False       # not checked yet; then (rows, mass) or None

    @property
    def active(self) -> bool:
        """True while the factors have a reference to co-rotate from."""
        return self.reference is not None

    def rebase(self, t, q, v, a, lam) -> None:
        """New factors at ``q``: their reference, and (once per run) the translation check."""
        self.reference = self.p.corotation_reference(q) if self.enabled else None
        if self.reference is not None and self._translations is False:
            self._translations = self._translation_symmetry(t, q, v, a, lam)

    def rotations(self, q):
        """The shells' rotations from the reference to ``q`` as the compiled product's arrays
        ``(starts, stops, R)``, or ``None`` when none has rotated."""
        rots = [(sl, R) for sl, R in self.p.corotations(q, self.reference)
                if 3.0 - np.trace(R) > IDENTITY_TOL]
        if not rots:
            return None
        return (np.array([sl.start for sl, _ in rots], dtype=np.int64),
                np.array([sl.stop for sl, _ in rots], dtype=np.int64),
                np.array([R for _, R in rots]))

    def solve(self, factors, rhs, rots, q, r, c):
        """``Q S_old^-1 Q^T rhs`` (``rhs`` is overwritten), with the exact translation."""
        rotate_blocks(rhs, *rots, False)
        x = factors.solve(rhs)
        rotate_blocks(x, *rots, True)
        if self._translations is not None:
            self._translate_exactly(q, x[:q.size], r, c)
        return x

    def _translation_symmetry(self, t, q, v, a, lam):
        """The coordinates a common translation moves ``(3, n_pos)`` and the total mass, if the
        model is free floating (its residual and constraints do not change under a translation,
        checked with one residual per axis), else ``None``."""
        T = self.p.translation_rows()
        if T is None:
            return None
        r0, phi0 = self.p.residual(t, q, v, a, lam)
        d = 1e-3 * self._length
        tol = 100.0 * float(self.p.force_noise) + 1e-10 * float(np.abs(r0).max())
        for k in range(3):
            qk = q.copy()
            qk[T[k]] += d
            rk, phik = self.p.residual(t, qk, v, a, lam)
            if np.abs(rk - r0).max() > tol or (phik.size and np.abs(phik - phi0).max() > 1e-9 * d):
                return None
        e = np.zeros((3, q.size))
        for k in range(3):
            e[k, T[k]] = 1.0
        mass = np.array([self.p.momenta(q, e[k])[0][k] for k in range(3)])
        return T, mass

    def _translate_exactly(self, q, dq, r, c):
        """Add to ``dq`` the common translation whose summed translational rows read
        ``t^T M dq = -c t^T r`` (exact for a free-floating model, whose forces and constraints a
        translation leaves unchanged)."""
        T, mass = self._translations
        P = self.p.linear_momentum(q, dq)
        for k in range(3):
            dq[T[k]] += (-c * r[T[k]].sum() - P[k]) / mass[k]
