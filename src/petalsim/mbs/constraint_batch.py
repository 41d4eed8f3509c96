"""First-order evaluation of all constraints: values ``Phi (m,)`` and Jacobian data into one
buffer (in :class:`~petalsim.mbs.layout.RowLayout` order), and their time terms.

Vectorized groups: all attachments (one compiled call), all framed rigid-rigid revolute joints
(:class:`~petalsim.mbs.revolute_batch.RevoluteBatch`) and the angle constraints on them (servos,
latches); the other constraints are evaluated one by one. Switched-off rows (and their Jacobian
entries) are zero.
"""
from __future__ import annotations

import numpy as np

from .constraints import AngleConstraint, Attachment, _attachment_kernel
from .joints import Revolute
from .kinematics import RigidSide
from .revolute_batch import RevoluteBatch
from .rotation import rotate_hessian_tensor


def _batchable(c) -> bool:
    """A framed revolute joint between two rigid bodies (:class:`RevoluteBatch` evaluates it)."""
    return (isinstance(c, Revolute) and c.mode == "framed"
            and isinstance(c.sa, RigidSide) and isinstance(c.sb, RigidSide))


class ConstraintBatch:
    """The constraints of a model in row order (see module docstring); ``layout`` their
    :class:`~petalsim.mbs.layout.RowLayout`, ``switches`` the
    :class:`~petalsim.mbs.switching.ConstraintSwitches` saying which are on, ``q0`` the initial
    coordinates (the attachments' constant Jacobian entries are set from it once)."""

    def __init__(self, constraints, layout, switches, q0):
        self.constraints, self.layout, self.switches = constraints, layout, switches
        self.m = layout.m
        self.jd = np.zeros(layout.jac_rows.size)
        self.attachments = self._attachment_maps(q0)
        revs = [c for c in constraints if _batchable(c)]
        self.revolutes = RevoluteBatch(revs) if revs else None
        #: the angle constraints evaluated with the revolute batch
        self.angles = self._revolute_maps(revs) if revs else []
        batched = {id(c) for c in [c for c in constraints if isinstance(c, Attachment)] + revs + self.angles}
        self._generic = [(layout.index(c), c) for c in constraints if id(c) not in batched]
        self._cache = (None, None, None, None, None)
        self._target_cache = (None, None)

    def _attachment_maps(self, q0):
        """Index maps of the compiled attachment call (``None`` without attachments): node
        coordinates, the bodies' coordinates, the rotation tensors of the body-fixed vectors,
        the rows and the Jacobian data positions of the d/dp blocks (the rest is constant and
        set here)."""
        att = [c for c in self.constraints if isinstance(c, Attachment)]
        if not att:
            return None
        rows_of = self.layout.rows_of
        node_g = np.concatenate([c.gdofs[:c._nr] for c in att])                 # (9 K,)
        body = np.concatenate([np.repeat(c.gdofs[None, c._nr:], c.k, axis=0) for c in att])  # (K, 7)
        V = np.concatenate([c.V for c in att])                                    # (K, 3, 3)
        rows = np.concatenate([rows_of(c).row0 + np.arange(c.m) for c in att])
        dp_pos = np.concatenate([rows_of(c).jac.start + c._nr + 3 * c.k + np.arange(36 * c.k) for c in att])
        for c in att:
            self.jd[rows_of(c).jac] = c.evaluate(q0[c.gdofs], 0.0)[1]
        # d(A(p) u)/dp = T_u p, T_u constant (3, 4, 4) per body vector u: (K, 36, 4)
        T = np.array([[rotate_hessian_tensor(u) for u in Vk] for Vk in V]).reshape(-1, 36, 4)
        return node_g, body, T, rows, dp_pos

    def _revolute_maps(self, revs):
        """Rows and Jacobian data positions of the batched revolutes and of the angle
        constraints on them; returns those angle constraints."""
        rows_of = self.layout.rows_of
        self._rev_rows = np.concatenate([rows_of(c).row0 + np.arange(5) for c in revs])
        self._rev_pos = np.concatenate([np.arange(rows_of(c).jac.start, rows_of(c).jac.stop) for c in revs])
        jid = {id(j): i for i, j in enumerate(revs)}
        ang = [c for c in self.constraints if isinstance(c, AngleConstraint) and id(c.joint) in jid]
        self._ang_joint = np.array([jid[id(c.joint)] for c in ang], dtype=np.int64)
        self._ang_rows = np.array([rows_of(c).row0 for c in ang], dtype=np.int64)
        self._ang_index = np.array([self.layout.index(c) for c in ang], dtype=np.int64)
        self._ang_pos = (np.array([rows_of(c).jac.start for c in ang], dtype=np.int64)[:, None]
                         + np.arange(14)) if ang else np.zeros((0, 14), np.int64)
        return ang

    def _angle_targets(self, t):
        ct, vals = self._target_cache
        if ct != t:
            vals = np.array([c.target(t) for c in self.angles])
            self._target_cache = (t, vals)
        return vals

    def first_order(self, t, q):
        """``(phi (m,), jacobian data)`` at ``(t, q)``. Cached for the last ``(t, q)`` and set of
        active constraints (the Newton loop asks for the constraints alone, then for the full
        residual at the same point)."""
        ct, ck, cq, phi, jd = self._cache
        key = self.switches.version
        if ct == t and ck == key and cq is not None and np.array_equal(cq, q):
            return phi, jd
        phi = np.zeros(self.m)
        jd = self.jd
        active = self.switches.active
        of = self.layout.of
        for i, c in self._generic:
            r = of[i]
            if not active[i]:
                phi[r.rows] = 0.0
                jd[r.jac] = 0.0
                continue
            val, jdc, _ = c.evaluate(q[c.gdofs], t)
            phi[r.rows] = val
            jd[r.jac] = jdc
        if self.attachments is not None:
            node_g, body, T, rows, dp_pos = self.attachments
            _attachment_kernel()(q, node_g, body, T, rows, dp_pos, phi, jd)
        if self.revolutes is not None:
            val, jac, _, _ = self.revolutes.evaluate(q)
            phi[self._rev_rows] = val.ravel()
            jd[self._rev_pos] = jac.ravel()
            if self.angles:
                th, g = self.revolutes.angles(q)
                act = active[self._ang_index]
                val = np.where(act, th[self._ang_joint] - self._angle_targets(t), 0.0)
                phi[self._ang_rows] = val
                jd[self._ang_pos] = g[self._ang_joint] * act[:, None]
        self._cache = (t, key, q.copy(), phi, jd)
        return phi, jd

    def forget(self):
        """Drop the cached evaluation (after an accepted step the joints' angle references move)."""
        self._cache = (None, None, None, None, None)

    # ------------------------------------------------------------------ time terms
    def _active(self):
        active = self.switches.active
        return [(c, r) for c, r, on in zip(self.constraints, self.layout.of, active) if on]

    def phi_t(self, t):
        """``dPhi/dt (m,)`` of the active constraints."""
        out = np.zeros(self.m)
        for c, r in self._active():
            out[r.rows] = c.phi_t(t)
        return out

    def rates(self, t, q, v):
        """``Phi_q v + Phi_t (m,)`` of the active constraints."""
        out = np.zeros(self.m)
        for c, r in self._active():
            _, jd, _ = c.evaluate(q[c.gdofs], t)
            out[r.rows] = np.bincount(c.jac_rows, weights=jd * v[r.gcols], minlength=c.m) + c.phi_t(t)
        return out

    def gamma(self, t, q, v):
        """``-(Phi_q v)_q v - Phi_tt (m,)`` of the active constraints (the acceleration
        equations' right-hand side)."""
        out = np.zeros(self.m)
        for c, r in self._active():
            out[r.rows] = -c.quad_terms(q[c.gdofs], v[c.gdofs], t) - c.phi_tt(t)
        return out
