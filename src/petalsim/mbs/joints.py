"""Revolute joints between any two bodies (ground, rigid, ANCF shell) and their hinge angle.

Equations (``x_a(P)`` is the point of body a at hinge point ``P``):

- both bodies framed (rigid or ground), one hinge point: the classical 5 equations, spherical
  ``x_a(P) - x_b(P) = 0`` and ``e_a . t1_b = e_a . t2_b = 0`` (body-a axis perpendicular to two
  body-b directions normal to the axis);
- at least one ANCF shell, hinge points ``P_1..P_K`` (K >= 2, coincident nodes of the meshes on
  the common edge): spherical at ``P_1`` (3 equations) and, at every further point, the relative
  displacement ``d_k = x_a(P_k) - x_b(P_k)`` perpendicular to the axis (2 equations,
  ``d_k . t1 = d_k . t2 = 0``). The displacement along the axis stays free, so the equations are
  independent (no redundant axial ties between two points of the same line) and no nodal
  slope is constrained. ``t1, t2`` are body-fixed normals to the axis when a body is framed,
  else (two shells) the normal of shell a at ``P_k`` and ``chord x (normal)``, with
  ``chord = x_a(P_K) - x_a(P_1)``, both scaled to unit length in the reference configuration.

Hinge angle: ``theta = atan2(|e| det[w_a, w_b, e], (e.e)(w_a.w_b) - (w_a.e)(w_b.e))``, the
rotation of ``w_b`` relative to ``w_a`` about ``e`` after projection on the plane normal to
``e`` (right-handed), where ``w`` is a body-fixed normal to the axis (framed body) or the sum of
the shell normals ``r_u x r_v`` at its hinge nodes, and ``e`` the axis of the framed body (a
preferred) or the chord of shell a. It is measured from the joint's initial configuration
(plus ``initial_angle``) and unwrapped continuously in time. Its gradient and Hessian follow
exactly from :mod:`petalsim.mbs.jet`, so drive torques enter as generalized forces
``tau * dtheta/dq`` with an exact linearization.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from .constraints import DenseConstraint
from .jet import Jet, _cross3, atan2, concat, cross, dot, mul, sqrt
from .kinematics import RigidSide, ShellSide, make_side, perpendiculars
from .revolute_batch import revolute_kernel
from .rotation import rotate_hessian_tensor


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Revolute(DenseConstraint):
    """A revolute joint (see module docstring)."""

    kind = "revolute"

    def __init__(self, name, body_a, body_b, points, axis, initial_angle=0.0):
        super().__init__(name)
        P = np.atleast_2d(np.asarray(points, dtype=float))
        sa = make_side(body_a, P, "points")
        sb = make_side(body_b, P, "points")
        self.sa, self.sb = sa, sb
        na = len(sa.gdofs)
        self.gdofs = np.concatenate([sa.gdofs, sb.gdofs]).astype(np.int64)
        n = len(self.gdofs)
        self.n_loc = n
        sa.bind(0, n)
        sb.bind(na, n)
        K = P.shape[0]
        if axis is None:
            if K < 2:
                raise InputError("axis: required for a revolute joint with a single point")
            axis = P[-1] - P[0]
        e = np.asarray(axis, dtype=float)
        if e.shape != (3,) or not np.all(np.isfinite(e)) or np.linalg.norm(e) < 1e-12:
            raise InputError(f"axis: must be a finite non-zero 3-vector, got {axis!r}")
        e = e / np.linalg.norm(e)
        if K >= 2:
            chord = P[-1] - P[0]
            if np.linalg.norm(chord) < 1e-12:
                raise InputError("points: the first and last hinge points must be distinct")
            c = chord / np.linalg.norm(chord)
            off = np.linalg.norm(np.cross(P - P[0], c), axis=1).max()
            if off > 1e-6 * np.linalg.norm(chord):
                raise InputError("points: the hinge points must lie on one straight line")
            if np.linalg.norm(np.cross(c, e)) > 1e-6:
                raise InputError(f"axis: must be parallel to the line through the hinge points {c.tolist()}, "
                                 f"got {e.tolist()}")
        self.framed = sa.framed and sb.framed
        self.initial_angle = float(initial_angle)
        self._cache = (None, None, None)
        if self.framed:
            self.mode = "framed"
            self.m = 5
            self.length_rows = np.array([True] * 3 + [False] * 2)
            t1, t2 = perpendiculars(e)
            self.sph_a = sa.to_body_point(P[0])
            self.sph_b = sb.to_body_point(P[0])
            self.e_a = sa.to_body_vector(e)
            self.t_b = (sb.to_body_vector(t1), sb.to_body_vector(t2))
            self.w_a_body = sa.to_body_vector(t1)
            self.w_b_body = sb.to_body_vector(t1)
            self._setup_framed_fast()
        else:
            if K < 2:
                raise InputError("points: a revolute joint with an ANCF shell needs at least two hinge "
                                 "points (coincident nodes) on the hinge line")
            self.mode = "flex"
            self.K = K
            self.m = 3 + 2 * (K - 1)
            self.length_rows = np.ones(self.m, dtype=bool)
            self.frame = sa if sa.framed else (sb if sb.framed else None)
            self.pts_a = [None if isinstance(sa, ShellSide) else sa.to_body_point(Pk) for Pk in P]
            self.pts_b = [None if isinstance(sb, ShellSide) else sb.to_body_point(Pk) for Pk in P]
            t1, t2 = perpendiculars(e)
            if self.frame is not None:
                self.t_frame = (self.frame.to_body_vector(t1), self.frame.to_body_vector(t2))
                self.e_frame = self.frame.to_body_vector(e)
            else:
                chord = sa.ref_position(K - 1) - sa.ref_position(0)
                self.n_scale = [1.0 / np.linalg.norm(sa.ref_normal(k)) for k in range(K)]
                self.c_scale = [1.0 / np.linalg.norm(np.cross(chord, sa.ref_normal(k))) for k in range(K)]
            # angle reference directions
            shell_w = {}
            for side in (sa, sb):
                if isinstance(side, ShellSide):
                    w = sum(side.ref_normal(k) for k in range(K))
                    wp = w - (w @ e) * e
                    if np.linalg.norm(wp) < 0.1 * np.linalg.norm(w):
                        raise InputError(f"axis: must lie (about) in the tangent plane of shell {side.body.name!r}")
                    shell_w[id(side)] = wp / np.linalg.norm(wp)
            wref = next(iter(shell_w.values()))
            self.w_a_body = None if isinstance(sa, ShellSide) else sa.to_body_vector(wref)
            self.w_b_body = None if isinstance(sb, ShellSide) else sb.to_body_vector(wref)
        self._set_dense_pattern()
        self.theta0 = 0.0
        x0 = self._initial_x()
        self.theta0 = float(self._raw_angle(x0, False).val[0])
        self.ref = self.initial_angle

    def _initial_x(self):
        parts = []
        for side in (self.sa, self.sb):
            b = side.body
            if isinstance(side, RigidSide):
                parts.append(b.q0())
            elif isinstance(side, ShellSide):
                parts.append(b.q_init[side.gdofs - b.offset])
        return np.concatenate(parts) if parts else np.zeros(0)

    def prepare(self):
        self.ref = self.initial_angle
        self._cache = (None, None, None)
        self._fast_cache = (None, None)

    # ------------------------------------------------------------------ geometry
    def _point(self, side, x, k, body_pts, second):
        if isinstance(side, ShellSide):
            return side.position(x, k, second)
        return side.point(x, body_pts[k], second)

    def _setup_framed_fast(self):
        """Stacked second-derivative tensors of the body vectors used by :meth:`_framed_first`."""
        self._fa = isinstance(self.sa, RigidSide)
        self._fb = isinstance(self.sb, RigidSide)
        va = np.array([self.sph_a, self.e_a, self.w_a_body])            # (3 vectors, 3)
        vb = np.array([self.sph_b, self.t_b[0], self.t_b[1], self.w_b_body])
        self._va, self._vb = va, vb
        self._Ta = np.concatenate([rotate_hessian_tensor(u) for u in va]) if self._fa else None
        self._Tb = np.concatenate([rotate_hessian_tensor(u) for u in vb]) if self._fb else None
        self._fast_cache = (None, None)
        # between two rigid bodies: RevoluteBatch's compiled closed form on this joint alone, on
        # its local coordinates (side a at sa.off, side b at sb.off)
        self._one = None
        if self._fa and self._fb:
            self._one = ((self.sa.off + np.arange(7, dtype=np.int64))[None, :],
                         (self.sb.off + np.arange(7, dtype=np.int64))[None, :],
                         np.ascontiguousarray(self._Ta.reshape(1, -1, 4)),
                         np.ascontiguousarray(self._Tb.reshape(1, -1, 4)), np.zeros(1))

    def _side_vectors(self, x, side, T, V, rigid):
        """Values ``(k, 3)`` and ``d/dp`` ``(k, 3, 4)`` of a framed side's body vectors."""
        if not rigid:
            return V, None
        p = x[side.off + 3:side.off + 7]
        J = (T @ p).reshape(-1, 3, 4)
        return 0.5 * (J @ p), J

    def _framed_first(self, x, angle):
        """Equations and raw angle of a framed joint with their gradients, in closed form.

        The same functions as the Jet path (which provides the Hessians); used in residuals.
        Returns ``(val (5,), jac (5, n))`` or, with ``angle``, ``(theta, grad (n,))``.
        """
        cx, res = self._fast_cache
        if cx is not None and np.array_equal(cx, x):
            return res[2:] if angle else res[:2]
        if self._one is not None:
            res = self._framed_first_compiled(x)
            self._fast_cache = (x.copy(), res)
            return res[2:] if angle else res[:2]
        sa, sb = self.sa, self.sb
        n = self.n_loc
        Va, Ja = self._side_vectors(x, sa, self._Ta, self._va, self._fa)
        Vb, Jb = self._side_vectors(x, sb, self._Tb, self._vb, self._fb)
        jac = np.zeros((5, n))
        val = np.empty(5)
        val[:3] = Va[0] - Vb[0]
        e, t1, t2 = Va[1], Vb[1], Vb[2]
        val[3], val[4] = e @ t1, e @ t2
        wa, wb = Va[2], Vb[2 + 1]
        ne = math.sqrt(e @ e)
        ab = _cross3(wa, wb)
        S = ab @ e
        dot_ab = wa @ wb
        C = ne * dot_ab
        rho = S * S + C * C
        g = np.zeros(n)
        if self._fa:
            o = sa.off
            val[:3] += x[o:o + 3]
            jac[(0, 1, 2), (o, o + 1, o + 2)] = 1.0
            jac[:3, o + 3:o + 7] = Ja[0]
            jac[3, o + 3:o + 7] = t1 @ Ja[1]
            jac[4, o + 3:o + 7] = t2 @ Ja[1]
            dS = _cross3(wb, e) @ Ja[2] + ab @ Ja[1]
            dC = (e @ Ja[1]) * (dot_ab / ne) + ne * (wb @ Ja[2])
            g[o + 3:o + 7] = (C * dS - S * dC) / rho
        if self._fb:
            o = sb.off
            val[:3] -= x[o:o + 3]
            jac[(0, 1, 2), (o, o + 1, o + 2)] = -1.0
            jac[:3, o + 3:o + 7] = -Jb[0]
            jac[3, o + 3:o + 7] = e @ Jb[1]
            jac[4, o + 3:o + 7] = e @ Jb[2]
            dS = _cross3(e, wa) @ Jb[3]
            dC = ne * (wa @ Jb[3])
            g[o + 3:o + 7] = (C * dS - S * dC) / rho
        res = (val, jac, math.atan2(S, C), g)
        self._fast_cache = (x.copy(), res)
        return res[2:] if angle else res[:2]

    def _framed_first_compiled(self, x):
        """:meth:`_framed_first` of a joint between two rigid bodies by :class:`RevoluteBatch`'s
        compiled closed form on this joint alone (the same functions; a spring on the hinge asks
        for the angle at every residual, where NumPy's call overhead would dominate)."""
        ia, ib, Ta, Tb, zero = self._one
        val, jac14, raw, g14 = np.empty((1, 5)), np.zeros((1, 5, 14)), np.empty(1), np.zeros((1, 14))
        revolute_kernel()(np.ascontiguousarray(x, dtype=float), ia, ib, Ta, Tb, zero, val, jac14, raw, g14)
        n = self.n_loc
        jac, g = np.zeros((5, n)), np.zeros(n)
        jac[:, ia[0]], jac[:, ib[0]] = jac14[0, :, :7], jac14[0, :, 7:]
        g[ia[0]], g[ib[0]] = g14[0, :7], g14[0, 7:]
        return val[0], jac, float(raw[0]), g

    def quad_terms(self, x, xd, t):
        if self.mode != "framed":
            return super().quad_terms(x, xd, t)
        # d^2/dt^2 of the equations at zero acceleration, in closed form (A(p) u is quadratic)
        sa, sb = self.sa, self.sb
        Va, Ja = self._side_vectors(x, sa, self._Ta, self._va, self._fa)
        Vb, Jb = self._side_vectors(x, sb, self._Tb, self._vb, self._fb)
        if self._fa:
            pd = xd[sa.off + 3:sa.off + 7]
            Da = Ja @ pd                                           # first derivatives (k, 3)
            Qa = (self._Ta @ pd).reshape(-1, 3, 4) @ pd            # pd^T T pd (k, 3)
        else:
            Da = Qa = np.zeros_like(Va)
        if self._fb:
            pd = xd[sb.off + 3:sb.off + 7]
            Db = Jb @ pd
            Qb = (self._Tb @ pd).reshape(-1, 3, 4) @ pd
        else:
            Db = Qb = np.zeros_like(Vb)
        out = np.empty(5)
        out[:3] = Qa[0] - Qb[0]
        for r, k in ((3, 1), (4, 2)):
            out[r] = Qa[1] @ Vb[k] + 2.0 * Da[1] @ Db[k] + Va[1] @ Qb[k]
        return out

    def jet(self, x, t, second):
        sa, sb = self.sa, self.sb
        if self.mode == "framed" and not second:
            val, jac = self._framed_first(x, False)
            return Jet(val, jac, None, False)
        if self.mode == "framed":
            sph = sa.point(x, self.sph_a, second) - sb.point(x, self.sph_b, second)
            ea = sa.direction(x, self.e_a, second)
            return concat([sph, dot(ea, sb.direction(x, self.t_b[0], second)),
                           dot(ea, sb.direction(x, self.t_b[1], second))])
        pa = [self._point(sa, x, k, self.pts_a, second) for k in range(self.K)]
        pb = [self._point(sb, x, k, self.pts_b, second) for k in range(self.K)]
        eqs = [pa[0] - pb[0]]
        if self.frame is not None:
            t1 = self.frame.direction(x, self.t_frame[0], second)
            t2 = self.frame.direction(x, self.t_frame[1], second)
        else:
            chord = pa[-1] - pa[0]
        for k in range(1, self.K):
            d = pa[k] - pb[k]
            if self.frame is None:
                nk = sa.normal(x, k, second)
                t1 = nk.scaled(self.n_scale[k])
                t2 = cross(chord, nk).scaled(self.c_scale[k])
            eqs += [dot(d, t1), dot(d, t2)]
        return concat(eqs)

    def _ref_dir(self, side, x, body_vec, second):
        if isinstance(side, ShellSide):
            w = side.normal(x, 0, second)
            for k in range(1, self.K):
                w = w + side.normal(x, k, second)
            return w
        return side.direction(x, body_vec, second)

    def _axis(self, x, second):
        if self.mode == "framed":
            return self.sa.direction(x, self.e_a, second)
        if self.frame is not None:
            return self.frame.direction(x, self.e_frame, second)
        return self.sa.position(x, self.K - 1, second) - self.sa.position(x, 0, second)

    def _raw_angle(self, x, second):
        if self.mode == "framed" and not second:
            th, g = self._framed_first(x, True)
            return Jet(np.array([th - self.theta0]), g[None, :], None, False)
        wa = self._ref_dir(self.sa, x, self.w_a_body, second)
        wb = self._ref_dir(self.sb, x, self.w_b_body, second)
        e = self._axis(x, second)
        ee = dot(e, e)
        S = mul(sqrt(ee), dot(cross(wa, wb), e))
        C = mul(ee, dot(wa, wb)) - mul(dot(wa, e), dot(wb, e))
        th = atan2(S, C)
        th.val = th.val - self.theta0
        return th

    def angle(self, x, second=False):
        """Unwrapped joint angle as a scalar :class:`Jet` [rad] (cached for the same ``x``)."""
        cx, cs, cj = self._cache
        if cx is not None and (cs or not second) and cx.shape == x.shape and np.array_equal(cx, x):
            return cj.copy_val()
        th = self._raw_angle(x, second)
        th.val = self.ref + np.array([_wrap(th.val[0] + self.initial_angle - self.ref)])
        self._cache = (x.copy(), second, th)
        return th.copy_val()

    def accept(self, x):
        """Move the unwrapping reference to the accepted state."""
        self._cache = (None, None, None)
        self.ref = float(self.angle(x, False).val[0])
        self._cache = (None, None, None)
