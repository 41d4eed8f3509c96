"""Constraint equations ``Phi(q, t) = 0`` of a multibody system.

Every constraint declares a constant sparsity pattern once, in its local coordinates
``x = q[gdofs]``: Jacobian entries ``(jac_rows, jac_cols)`` and Hessian entries
``(hess_rows, hess_cols)`` of ``sum_i lambda_i Phi_i``; each evaluation returns the values in
that order. ``length_rows (m,)`` marks the equations measured in metres (the others are
dimensionless or radians); tolerances and the reported violation use it.

- :class:`DenseConstraint`: a few equations written with :class:`~petalsim.mbs.jet.Jet`
  (joints, angle constraints), full local pattern.
- :class:`Normalization`: ``(p.p - 1)/2 = 0`` of every rigid body, vectorized.
- :class:`FixRigid`, :class:`FixDofs`: linear; :class:`Attachment`: ANCF nodes (position and
  both gradients) rigidly attached to a rigid body, vectorized over the nodes.
- :class:`AngleConstraint`: ``theta(q) - theta_p(t) = 0`` on a revolute joint (servo, latch),
  whose multiplier is minus the drive torque.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from .rotation import (TA, compiled_rotated_vectors, quaternion_conjugate, quaternion_left, rotate_hessian,
                       rotate_jacobian, rotated_vectors, rotation_matrix)


def _grid(m, n):
    r, c = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    return r.ravel(), c.ravel()


class Constraint:
    """Base class: see module docstring."""

    kind = "constraint"
    #: whether the constraint acts at the start of a run (the compiled model's
    #: :class:`~petalsim.mbs.switching.ConstraintSwitches` then owns the state)
    initially_active = True

    def __init__(self, name: str):
        self.name = name

    m: int
    gdofs: np.ndarray
    length_rows: np.ndarray
    jac_rows: np.ndarray
    jac_cols: np.ndarray
    hess_rows: np.ndarray
    hess_cols: np.ndarray

    def evaluate(self, x, t, lam=None):
        """``(phi (m,), jac_data, hess_data or None)``; the Hessian of ``lam . Phi`` if ``lam``."""
        raise NotImplementedError

    def quad_terms(self, x, xd, t) -> np.ndarray:
        """``xd^T (d^2 Phi_i / dx^2) xd`` per equation ``(m,)``."""
        return np.zeros(self.m)

    def phi_t(self, t) -> np.ndarray:
        return np.zeros(self.m)

    def phi_tt(self, t) -> np.ndarray:
        return np.zeros(self.m)

    def prepare(self):
        """Called before a run."""


class DenseConstraint(Constraint):
    """Equations given by :meth:`jet` (a :class:`Jet` of the local coordinates)."""

    def _set_dense_pattern(self):
        n = len(self.gdofs)
        self.jac_rows, self.jac_cols = _grid(self.m, n)
        self.hess_rows, self.hess_cols = _grid(n, n)

    def jet(self, x, t, second):
        raise NotImplementedError

    def evaluate(self, x, t, lam=None):
        j = self.jet(x, t, lam is not None)
        h = None
        if lam is not None:
            h = np.einsum("i,inm->nm", lam, j.hess_or_zero()).ravel()
        return j.val, j.jac.ravel(), h

    def quad_terms(self, x, xd, t):
        j = self.jet(x, t, True)
        return np.einsum("n,inm,m->i", xd, j.hess_or_zero(), xd)


class Normalization(Constraint):
    """``(p_b . p_b - 1) / 2 = 0`` for every rigid body ``b``."""

    kind = "normalization"

    def __init__(self, group):
        super().__init__("euler-parameter normalization")
        nb = group.nb
        self.m = nb
        self.gdofs = group.ip.ravel()
        self.length_rows = np.zeros(nb, dtype=bool)
        b = np.repeat(np.arange(nb), 4)
        self.jac_rows, self.jac_cols = b, np.arange(4 * nb)
        self.hess_rows = self.hess_cols = np.arange(4 * nb)

    def evaluate(self, x, t, lam=None):
        p = x.reshape(-1, 4)
        phi = 0.5 * (np.einsum("bi,bi->b", p, p) - 1.0)
        h = None if lam is None else np.repeat(lam, 4)
        return phi, x.copy(), h

    def quad_terms(self, x, xd, t):
        pd = xd.reshape(-1, 4)
        return np.einsum("bi,bi->b", pd, pd)


class FixRigid(Constraint):
    """Rigid body held at its initial pose: ``r - r0 = 0`` and ``vec(conj(p0) p) = 0``."""

    kind = "fix"

    def __init__(self, name, body):
        super().__init__(name)
        self.m = 6
        self.gdofs = body.dofs()
        self.length_rows = np.array([True] * 3 + [False] * 3)
        self.r0 = body.r0.copy()
        self.Lp = quaternion_left(quaternion_conjugate(body.p0))[1:]      # (3, 4)
        self.jac_rows = np.concatenate([np.arange(3), np.repeat(np.arange(3, 6), 4)])
        self.jac_cols = np.concatenate([np.arange(3), np.tile(np.arange(3, 7), 3)])
        self._jac = np.concatenate([np.ones(3), self.Lp.ravel()])
        self.hess_rows = self.hess_cols = np.zeros(0, dtype=np.int64)

    def evaluate(self, x, t, lam=None):
        phi = np.concatenate([x[:3] - self.r0, self.Lp @ x[3:]])
        return phi, self._jac, None if lam is None else np.zeros(0)


class FixDofs(Constraint):
    """Coordinates held at their initial values (fixed ANCF nodes): ``x - x0 = 0``."""

    kind = "fix"

    def __init__(self, name, gdofs, x0, length_rows):
        super().__init__(name)
        self.gdofs = np.asarray(gdofs, dtype=np.int64)
        self.m = len(self.gdofs)
        self.x0 = np.asarray(x0, dtype=float).copy()
        self.length_rows = np.asarray(length_rows, dtype=bool)
        self.jac_rows = self.jac_cols = np.arange(self.m)
        self._jac = np.ones(self.m)
        self.hess_rows = self.hess_cols = np.zeros(0, dtype=np.int64)

    def evaluate(self, x, t, lam=None):
        return x - self.x0, self._jac, None if lam is None else np.zeros(0)


class Attachment(Constraint):
    """ANCF nodes rigidly attached to a rigid body (9 equations per node).

    For node ``i``: ``r_i - (r + A s_i) = 0``, ``r_u,i - A u_i = 0``, ``r_v,i - A v_i = 0`` with
    ``s_i, u_i, v_i`` the initial offset and gradients in body axes. The node's 9 coordinates
    enter with an identity Jacobian, so the equations are independent of each other and of the
    body's normalization.
    """

    kind = "attachment"

    def __init__(self, name, shell, nodes, rigid):
        super().__init__(name)
        nodes = np.asarray(nodes, dtype=np.int64)
        k = len(nodes)
        self.k = k
        node_g = (shell.offset + 9 * nodes[:, None] + np.arange(9)).ravel()
        self.gdofs = np.concatenate([node_g, rigid.dofs()])
        self.m = 9 * k
        self.length_rows = np.tile(np.array([True] * 3 + [False] * 6), k)
        A0 = rotation_matrix(rigid.p0)
        qn = shell.q_init[(9 * nodes[:, None] + np.arange(9)).ravel()].reshape(k, 3, 3)
        V = np.einsum("ba,kvb->kva", A0, qn)          # A0^T applied: body-axis vectors
        V[:, 0] -= A0.T @ rigid.r0
        self.V = V                                      # (k, 3 vectors, 3)
        nr = 9 * k
        rows_id = np.arange(nr)
        rows_r = (9 * np.arange(k)[:, None] + np.arange(3)).ravel()
        cols_r = np.tile(nr + np.arange(3), k)
        rows_p = np.repeat(np.arange(nr), 4)
        cols_p = np.tile(nr + 3 + np.arange(4), nr)
        self.jac_rows = np.concatenate([rows_id, rows_r, rows_p])
        self.jac_cols = np.concatenate([np.arange(nr), cols_r, cols_p])
        self._const = np.concatenate([np.ones(nr), -np.ones(3 * k)])
        pr, pc = _grid(4, 4)
        self.hess_rows, self.hess_cols = nr + 3 + pr, nr + 3 + pc
        self._nr = nr

    def evaluate(self, x, t, lam=None):
        nr = self._nr
        r, p = x[nr:nr + 3], x[nr + 3:nr + 7]
        AV = np.einsum("ab,kvb->kva", rotation_matrix(p), self.V)
        AV[:, 0] += r
        phi = x[:nr] - AV.reshape(-1)
        dp = -rotate_jacobian(p, self.V)                 # (k, 3, 3, 4)
        jac = np.concatenate([self._const, dp.reshape(-1)])
        h = None
        if lam is not None:
            h = -rotate_hessian(lam.reshape(self.k, 3, 3), self.V).sum(axis=(0, 1)).ravel()
        return phi, jac, h

    def quad_terms(self, x, xd, t):
        nr = self._nr
        pd = xd[nr + 3:nr + 7]
        return -2.0 * np.einsum("j,k,jkab,nvb->nva", pd, pd, TA, self.V).reshape(-1)


def _time_derivatives(fn, t, h=1e-5):
    """First and second derivative of a scalar function of time by central differences."""
    f0, fp, fm = fn(t), fn(t + h), fn(t - h)
    return (fp - fm) / (2 * h), (fp - 2 * f0 + fm) / (h * h)


class AngleConstraint(DenseConstraint):
    """Prescribed angle of a revolute joint, ``theta(q) - theta_p(t) = 0``.

    The multiplier ``lambda`` is minus the drive torque on ``body_b`` about the joint axis
    (``tau = -lambda`` [N m]). ``theta_p'`` and ``theta_p''`` (needed only for consistent
    initial velocities and accelerations, and after a latch) come from ``rate_fn``/``accel_fn``
    when given, else from central differences of ``angle_fn``.
    """

    kind = "servo"

    def __init__(self, name, joint, angle_fn, rate_fn=None, accel_fn=None, active=True, breakpoints=()):
        super().__init__(name)
        self.joint = joint
        #: times [s] where the prescribed angle is not smooth (error-controlled steps end there)
        self.breakpoints = tuple(float(b) for b in breakpoints)
        self.angle_fn, self.rate_fn, self.accel_fn = angle_fn, rate_fn, accel_fn
        self.m = 1
        self.gdofs = joint.gdofs
        self.length_rows = np.zeros(1, dtype=bool)
        self.initially_active = bool(active)
        self._set_dense_pattern()

    def target(self, t) -> float:
        return float(self.angle_fn(t))

    def jet(self, x, t, second):
        th = self.joint.angle(x, second)
        th.val = th.val - self.target(t)
        return th

    def phi_t(self, t):
        if self.rate_fn is not None:
            return -np.array([float(self.rate_fn(t))])
        return -np.array([_time_derivatives(self.target, t)[0]])

    def phi_tt(self, t):
        if self.accel_fn is not None:
            return -np.array([float(self.accel_fn(t))])
        return -np.array([_time_derivatives(self.target, t)[1]])


# ---- compiled batch of all attachments (used by petalsim.mbs.assembly) ----------------------
def _attachment_batch(q, node_g, body, T, rows, dp_pos, phi, jd):  # pragma: no cover - compiled
    """All attachment equations ``x_i - (r + A(p) u_i) = 0`` (node ``i``'s position and two
    gradients, ``u_i`` body-fixed) and their d/dp entries ``-T_u p``, written into ``phi`` and
    the Jacobian buffer ``jd`` (the identity and -I entries are constant, set once)."""
    K = body.shape[0]
    V = np.empty((3, 3))
    dV = np.empty((3, 3, 4))
    for k in range(K):
        _rotated_vectors(T, k, 3, q, body[k, 3:7], V, dV)
        for v in range(3):
            for c in range(3):
                for l in range(4):
                    jd[dp_pos[36 * k + 12 * v + 4 * c + l]] = -dV[v, c, l]
                i = 9 * k + 3 * v + c
                x = V[v, c]
                if v == 0:
                    x += q[body[k, c]]
                phi[rows[i]] = q[node_g[i]] - x


@lru_cache(maxsize=1)
def _attachment_kernel():
    """:func:`_attachment_batch` compiled by Numba on first use (cached on disk): with many
    attached nodes the NumPy version is dominated by small-array overheads."""
    from numba import njit
    global _rotated_vectors
    _rotated_vectors = compiled_rotated_vectors()      # resolved when Numba compiles the batch
    return njit(cache=True, fastmath=False, nogil=True, error_model="numpy")(_attachment_batch)


_rotated_vectors = rotated_vectors
