"""Points, directions and normals on bodies, as :class:`~petalsim.mbs.jet.Jet` of a joint's local
coordinates.

A joint concatenates the coordinates it touches of its two bodies into a local vector ``x``
(a rigid body contributes its 7 coordinates, a shell the 9 coordinates of each node it uses);
each :class:`Side` knows its slice ``[off, off + len(gdofs))`` of ``x`` and builds:

- rigid body: material point ``r + A(p) s'`` and direction ``A(p) u'`` (``s', u'`` in body axes),
  quadratic in ``p`` with the constant second derivatives of :mod:`petalsim.mbs.rotation`;
- ground: constant points and directions (body axes = global axes);
- ANCF shell: nodal position ``r_i``, gradients ``r_u, r_v`` (linear) and the surface normal
  ``r_u x r_v`` (bilinear) at the nodes of the joint.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from .bodies import Ground, RigidBody, ShellBody
from .jet import Jet, cross
from .rotation import rotate_hessian_tensor, rotation_matrix


class Side:
    """One body's share of a joint's local coordinates."""

    framed = False

    def __init__(self, body):
        self.body = body
        self.off = 0
        self.n_loc = 0
        self.gdofs = np.zeros(0, dtype=np.int64)

    def bind(self, off: int, n_loc: int):
        self.off, self.n_loc = off, n_loc


class GroundSide(Side):
    framed = True

    def __init__(self, body: Ground):
        super().__init__(body)

    def to_body_point(self, P) -> np.ndarray:
        return np.asarray(P, dtype=float)

    def to_body_vector(self, u) -> np.ndarray:
        return np.asarray(u, dtype=float)

    def point(self, x, s, second=False) -> Jet:
        return Jet.constant(s, self.n_loc, second)

    def direction(self, x, u, second=False) -> Jet:
        return Jet.constant(u, self.n_loc, second)


class RigidSide(Side):
    framed = True

    def __init__(self, body: RigidBody):
        super().__init__(body)
        self.gdofs = body.dofs()
        self._A0 = rotation_matrix(body.p0)
        self._hcache = {}

    def to_body_point(self, P) -> np.ndarray:
        return self._A0.T @ (np.asarray(P, dtype=float) - self.body.r0)

    def to_body_vector(self, u) -> np.ndarray:
        return self._A0.T @ np.asarray(u, dtype=float)

    def _tensor(self, s):
        """``Ts (3, 4, 4)`` = d^2(A(p) s)/dp^2 (constant): ``d(A s)/dp = Ts p``, ``A s = p.Ts p / 2``."""
        key = tuple(s)
        T = self._hcache.get(key)
        if T is None:
            T = self._hcache[key] = rotate_hessian_tensor(np.asarray(s, dtype=float))
        return T

    def _hess(self, s, with_r):
        key = (tuple(s), with_r, self.off, self.n_loc)
        h = self._hcache.get(key)
        if h is None:
            h = np.zeros((3, self.n_loc, self.n_loc))
            ip = slice(self.off + 3, self.off + 7)
            h[:, ip, ip] = self._tensor(s)
            self._hcache[key] = h
        return h

    def _vec(self, x, s, with_r, second):
        o = self.off
        p = x[o + 3:o + 7]
        Jp = self._tensor(s) @ p                     # (3, 4)
        jac = np.zeros((3, self.n_loc))
        jac[:, o + 3:o + 7] = Jp
        val = 0.5 * (Jp @ p)
        if with_r:
            val = val + x[o:o + 3]
            jac[0, o], jac[1, o + 1], jac[2, o + 2] = 1.0, 1.0, 1.0
        return Jet(val, jac, self._hess(s, with_r) if second else None, second)

    def point(self, x, s, second=False) -> Jet:
        return self._vec(x, s, True, second)

    def direction(self, x, u, second=False) -> Jet:
        return self._vec(x, u, False, second)


class ShellSide(Side):
    """The nodes ``nodes`` of a shell taking part in a joint (9 local coordinates each)."""

    def __init__(self, body: ShellBody, nodes):
        super().__init__(body)
        self.nodes = np.asarray(nodes, dtype=np.int64)
        self.gdofs = (body.offset + 9 * self.nodes[:, None] + np.arange(9)).ravel()

    def _slot(self, x, start, second) -> Jet:
        jac = np.zeros((3, self.n_loc))
        jac[0, start], jac[1, start + 1], jac[2, start + 2] = 1.0, 1.0, 1.0
        return Jet(x[start:start + 3], jac, None, second)

    def position(self, x, k, second=False) -> Jet:
        return self._slot(x, self.off + 9 * k, second)

    def gradient(self, x, k, which, second=False) -> Jet:
        return self._slot(x, self.off + 9 * k + 3 + 3 * which, second)

    def normal(self, x, k, second=False) -> Jet:
        return cross(self.gradient(x, k, 0, second), self.gradient(x, k, 1, second))

    # reference values (initial configuration of the body)
    def ref_position(self, k) -> np.ndarray:
        i = 9 * self.nodes[k]
        return self.body.q_init[i:i + 3]

    def ref_normal(self, k) -> np.ndarray:
        i = 9 * self.nodes[k]
        return np.cross(self.body.q_init[i + 3:i + 6], self.body.q_init[i + 6:i + 9])


def shell_nodes_at(body: ShellBody, points: np.ndarray, name: str) -> np.ndarray:
    """Indices of the nodes of ``body`` at ``points (k, 3)`` (initial configuration)."""
    X = body.q_init[body.position_dofs]                     # (n_nodes, 3)
    size = max(1.0, float(np.ptp(X, axis=0).max()))
    out = []
    for P in np.atleast_2d(points):
        d = np.linalg.norm(X - P, axis=1)
        i = int(np.argmin(d))
        if d[i] > 1e-6 * size:
            raise InputError(f"{name}: no node of shell {body.name!r} at {P.tolist()} "
                             f"(nearest at distance {d[i]:.3g} m)")
        out.append(i)
    return np.array(out, dtype=np.int64)


def make_side(body, points=None, name="point"):
    if isinstance(body, Ground):
        return GroundSide(body)
    if isinstance(body, RigidBody):
        return RigidSide(body)
    return ShellSide(body, shell_nodes_at(body, points, name))


def perpendiculars(e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing the unit vector ``e`` to a right-handed frame ``(t1, t2, e)``."""
    k = int(np.argmin(np.abs(e)))
    t1 = np.cross(e, np.eye(3)[k])
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(e, t1)
