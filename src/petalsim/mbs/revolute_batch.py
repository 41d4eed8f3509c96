"""Framed revolute joints between two rigid bodies evaluated together: the first-order closed
form of :meth:`petalsim.mbs.joints.Revolute._framed_first` as arrays over the joints, one
compiled call per residual."""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .rotation import compiled_rotated_vectors, rotate_hessian_tensor, rotated_vectors


class RevoluteBatch:
    """Framed revolute joints between two rigid bodies, evaluated together (first order).

    The same functions as :meth:`Revolute._framed_first` (equations, their Jacobian, the raw
    hinge angle and its gradient, all in closed form) as arrays over the ``J`` joints, so that a
    residual costs a few NumPy calls instead of a Python call chain per joint. Hessians (needed
    only when the iteration matrix is refactorized) stay with the per-joint Jet path.
    """

    def __init__(self, joints):
        self.joints = list(joints)
        self.ia = np.array([j.sa.body.dofs() for j in self.joints], dtype=np.int64)   # (J, 7)
        self.ib = np.array([j.sb.body.dofs() for j in self.joints], dtype=np.int64)
        self.idx = np.concatenate([self.ia, self.ib], axis=1)      # (J, 14): the gradients' columns
        self.va = np.array([j._va for j in self.joints])          # (J, 3, 3): sph_a, e_a, w_a
        self.vb = np.array([j._vb for j in self.joints])          # (J, 4, 3): sph_b, t1, t2, w_b
        self.theta0 = np.array([j.theta0 for j in self.joints])
        self.initial = np.array([j.initial_angle for j in self.joints])
        self._cache = (None, None)
        # d(A(p) u)/dp = T_u p with T_u = d^2(A u)/dp^2 constant: stacked (J, k * 12, 4)
        J = len(self.joints)
        self.Ta = np.array([[rotate_hessian_tensor(u) for u in va] for va in self.va]).reshape(J, 36, 4)
        self.Tb = np.array([[rotate_hessian_tensor(u) for u in vb] for vb in self.vb]).reshape(J, 48, 4)

    def evaluate(self, q):
        """``(val (J, 5), jac (J, 5, 14), raw angle (J,), grad (J, 14))`` at ``q`` (cached)."""
        cq, res = self._cache
        if cq is not None and np.array_equal(cq, q):
            return res
        J = len(self.joints)
        val, jac, raw, g = np.empty((J, 5)), np.zeros((J, 5, 14)), np.empty(J), np.zeros((J, 14))
        revolute_kernel()(q, self.ia, self.ib, self.Ta, self.Tb, self.theta0, val, jac, raw, g)
        res = (val, jac, raw, g)
        self._cache = (q.copy(), res)
        return res

    def refs(self) -> np.ndarray:
        return np.array([j.ref for j in self.joints])

    def angles(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Unwrapped joint angles ``(J,)`` (as :meth:`Revolute.angle`) and gradients ``(J, 14)``."""
        _, _, raw, g = self.evaluate(q)
        ref = self.refs()
        d = raw + self.initial - ref
        return ref + (d + math.pi) % (2.0 * math.pi) - math.pi, g

    def accept(self, q):
        """Move every joint's unwrapping reference to the accepted state (:meth:`Revolute.accept`)."""
        th, _ = self.angles(q)
        for j, a in zip(self.joints, th):
            j._cache = (None, None, None)
            j.ref = float(a)

    def prepare(self):
        self._cache = (None, None)


def _revolute_batch(q, ia, ib, Ta, Tb, theta0, val, jac, raw, g):  # pragma: no cover - compiled
    """Loop body of :meth:`RevoluteBatch.evaluate` (compiled by Numba on first use).

    Per joint: ``V_k = A(p) u_k = p.T_k p / 2`` and ``d V_k/dp = T_k p`` for the body vectors
    (a: spherical point, axis e, reference w_a; b: spherical point, t1, t2, w_b); equations
    ``r_a + V_a0 - r_b - V_b0 = 0``, ``e.t1 = e.t2 = 0``; raw angle ``atan2(S, C) - theta0`` with
    ``S = (w_a x w_b).e``, ``C = |e| w_a.w_b`` (``w_a.e = 0`` identically, see
    :meth:`Revolute._framed_first`) and its exact gradient. ``jac`` and ``g`` must be zeroed.
    """
    J = ia.shape[0]
    Va = np.empty((3, 3))
    Vb = np.empty((4, 3))
    Ja = np.empty((3, 3, 4))
    Jb = np.empty((4, 3, 4))
    for j in range(J):
        _rotated_vectors(Ta, j, 3, q, ia[j, 3:7], Va, Ja)
        _rotated_vectors(Tb, j, 4, q, ib[j, 3:7], Vb, Jb)
        e0, e1, e2 = Va[1, 0], Va[1, 1], Va[1, 2]
        for c in range(3):
            val[j, c] = q[ia[j, c]] + Va[0, c] - q[ib[j, c]] - Vb[0, c]
            jac[j, c, c] = 1.0
            jac[j, c, 7 + c] = -1.0
            for l in range(4):
                jac[j, c, 3 + l] = Ja[0, c, l]
                jac[j, c, 10 + l] = -Jb[0, c, l]
        val[j, 3] = e0 * Vb[1, 0] + e1 * Vb[1, 1] + e2 * Vb[1, 2]
        val[j, 4] = e0 * Vb[2, 0] + e1 * Vb[2, 1] + e2 * Vb[2, 2]
        for l in range(4):
            jac[j, 3, 3 + l] = Vb[1, 0] * Ja[1, 0, l] + Vb[1, 1] * Ja[1, 1, l] + Vb[1, 2] * Ja[1, 2, l]
            jac[j, 4, 3 + l] = Vb[2, 0] * Ja[1, 0, l] + Vb[2, 1] * Ja[1, 1, l] + Vb[2, 2] * Ja[1, 2, l]
            jac[j, 3, 10 + l] = e0 * Jb[1, 0, l] + e1 * Jb[1, 1, l] + e2 * Jb[1, 2, l]
            jac[j, 4, 10 + l] = e0 * Jb[2, 0, l] + e1 * Jb[2, 1, l] + e2 * Jb[2, 2, l]
        wa0, wa1, wa2 = Va[2, 0], Va[2, 1], Va[2, 2]
        wb0, wb1, wb2 = Vb[3, 0], Vb[3, 1], Vb[3, 2]
        ne = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        ab0, ab1, ab2 = wa1 * wb2 - wa2 * wb1, wa2 * wb0 - wa0 * wb2, wa0 * wb1 - wa1 * wb0
        S = ab0 * e0 + ab1 * e1 + ab2 * e2
        dot_ab = wa0 * wb0 + wa1 * wb1 + wa2 * wb2
        C = ne * dot_ab
        rho = S * S + C * C
        be0, be1, be2 = wb1 * e2 - wb2 * e1, wb2 * e0 - wb0 * e2, wb0 * e1 - wb1 * e0      # w_b x e
        ea0, ea1, ea2 = e1 * wa2 - e2 * wa1, e2 * wa0 - e0 * wa2, e0 * wa1 - e1 * wa0      # e x w_a
        for l in range(4):
            dS = (be0 * Ja[2, 0, l] + be1 * Ja[2, 1, l] + be2 * Ja[2, 2, l]
                  + ab0 * Ja[1, 0, l] + ab1 * Ja[1, 1, l] + ab2 * Ja[1, 2, l])
            dC = ((e0 * Ja[1, 0, l] + e1 * Ja[1, 1, l] + e2 * Ja[1, 2, l]) * (dot_ab / ne)
                  + ne * (wb0 * Ja[2, 0, l] + wb1 * Ja[2, 1, l] + wb2 * Ja[2, 2, l]))
            g[j, 3 + l] = (C * dS - S * dC) / rho
            dS = ea0 * Jb[3, 0, l] + ea1 * Jb[3, 1, l] + ea2 * Jb[3, 2, l]
            dC = ne * (wa0 * Jb[3, 0, l] + wa1 * Jb[3, 1, l] + wa2 * Jb[3, 2, l])
            g[j, 10 + l] = (C * dS - S * dC) / rho
        raw[j] = math.atan2(S, C) - theta0[j]


@lru_cache(maxsize=1)
def revolute_kernel():
    """:func:`_revolute_batch` compiled (Numba imported on first use; cached on disk). Why
    compiled: the NumPy version is ~60 small array operations per residual, each dominated by
    its call overhead."""
    from numba import njit
    global _rotated_vectors
    _rotated_vectors = compiled_rotated_vectors()      # resolved when Numba compiles the batch
    return njit(cache=True, fastmath=False, nogil=True, error_model="numpy")(_revolute_batch)


_rotated_vectors = rotated_vectors
