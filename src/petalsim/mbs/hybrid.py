"""Hybrid-coordinate bodies (the hybrid coordinate method, a floating frame of reference
formulation): a shell's small elastic deformation in a few modes, carried by a rigid reference
frame.

Names: the library calls this body *hybrid* everywhere (this module, :class:`HybridBody`,
:class:`~petalsim.mbs.hybrid_weld.HybridWeld`, :meth:`petalsim.mbs.System.add_hybrid_shell`,
body kind ``"hybrid"``); a scenario selects it with ``method = "hcm"`` and configures it in its
``[hcm]`` table (the *hybrid coordinate method* of the paper); the formulation is Shabana's floating frame of
reference (FFRF). The coordinates the body adds are its *modal* coordinates ``eta``.

The frame is an existing rigid body of the system (its own mass and inertia stay: a hinge
bracket, a hub); the shell is clamped to it at ``interface`` nodes, so its modes are the
fixed-interface normal modes of the shell on the frame, which with the frame's six rigid-body
motions are the Craig-Bampton basis of a rigid interface (Craig & Bampton 1968). A material
point of the shell at reference position ``u0`` in the frame is at

    r = R + A(p) (u0 + Phi(u0) eta),      u(eta) = S(xi) C(eta),  C = C0 + sum_k eta_k Phi_k

with ``R, p`` the frame's coordinates (origin, Euler parameters), ``eta (n_m,)`` the modal
coordinates [sqrt(kg) m: mass-normalized modes] and ``S(xi)`` the ANCF shape functions: every
field is a linear combination of the element set's nodal coefficient vectors, so every inertia
shape integral of Shabana's formulation (*Dynamics of Multibody Systems*, ch. 5) is exact from
the shell's consistent scalar mass matrix ``M_s`` and the coefficient arrays (for two fields
``a = S c_a``, ``b = S c_b``: ``int rho a b^T dV = c_a^T M_s c_b``):

    m = t^T M_s t,  S(eta) = C^T M_s t,  S_Phi = [Phi_k^T M_s t],  U(eta) = C^T M_s C,
    J(eta) = tr(U) I - U,  P_k(eta) = Phi_k^T M_s C,  M_we[:, k] = int rho u x Phi_k,
    M_ee[k, l] = tr(Phi_k^T M_s Phi_l),  K_lk = int rho Phi_l x Phi_k

(``t``: the coefficients of a unit translation). D'Alembert's principle with
``r'' = R'' + A [w' x u + w x (w x u) + 2 w x Phi eta' + Phi eta'']`` (``w = 2 G p'`` the body
angular velocity) gives the inertial forces, with no term dropped:

    R:   m R'' + A [S_Phi eta'' - S~ w' + w x (w x S) + 2 w x (S_Phi eta')]
    p:   2 G^T [S~ A^T R'' + J w' + w x J w + 2 sum_k eta'_k (tr P_k I - P_k) w + M_we eta'']
    eta: S_Phi^T A^T R'' + M_we^T w' + [w^T P_k w - |w|^2 tr P_k]_k + 2 [w . sum_l K_lk eta'_l]_k
         + M_ee eta''

plus the modal stiffness ``diag(omega_k^2) eta`` and stiffness-proportional damping
``beta diag(omega_k^2) eta'`` (the shell's Kelvin-Voigt damping, modally). Elasticity is linear
in ``eta``: no geometric stiffening, the method's known limit for large deformation.
"""
from __future__ import annotations

import logging

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import InputError
from ..shell_model import ShellModel
from ._hybrid_numba import hybrid_residual, hybrid_tangents
from .rotation import G_matrix, quaternion_from_matrix, rotation_matrix

log = logging.getLogger(__name__)


def _axial(Y: np.ndarray) -> np.ndarray:
    """``int rho a x b`` from ``Y = int rho a b^T`` (..., 3, 3)."""
    return np.stack([Y[..., 1, 2] - Y[..., 2, 1], Y[..., 2, 0] - Y[..., 0, 2],
                     Y[..., 0, 1] - Y[..., 1, 0]], axis=-1)


def _cross(a, b):
    """Cross product of two 3-vectors (without np.cross's argument handling, which costs more
    than the products for one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _bcross(a, b):
    """Row-wise cross products of ``(B, 3)`` arrays (written into one array: np.stack and
    np.cross cost more than the products for the residual's B = 1)."""
    out = np.empty((a.shape[0], 3))
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class HybridBody:
    """A shell as a floating-frame body on a rigid ``frame`` (see module docstring).

    ``element``: the shell's element set on its *reference* mesh; ``q_frame_ref``: the frame's
    pose ``(R, p)`` in that reference configuration; ``q_shell_init``: the shell's initial ANCF
    coordinates (the frame moved rigidly with it, so that ``eta = 0`` at the start);
    ``interface``: the nodes clamped to the frame; ``n_modes``; ``damping`` beta [s];
    ``markers``: node sets where rigid bodies attach
    (:class:`~petalsim.mbs.hybrid_weld.HybridWeld`), interfaces of a
    Craig-Bampton basis: the normal modes are those with ``interface`` and every marker clamped,
    and each marker adds the six static constraint modes of a unit rigid motion of its nodes (the
    others free of load), so a marker's nodes move rigidly, as a bonded bracket makes them, and
    the static stiffness at each marker is the full shell's; the basis is then re-diagonalized
    (Ritz vectors, ``n_modes + 6 len(markers)`` modes)."""

    kind = "hybrid"

    def __init__(self, name, frame, element, interface, n_modes, q_frame_ref, damping=0.0, markers=()):
        self.name = name
        self.frame = frame
        self.element = element
        self.n = int(n_modes)
        if self.n < 0:
            raise InputError(f"n_modes: must be >= 0, got {n_modes!r}")
        self.damping = float(damping)
        self.offset = -1
        R0 = np.asarray(q_frame_ref[:3], float)
        A0 = rotation_matrix(np.asarray(q_frame_ref[3:7], float))
        q_ref = np.asarray(element.q_ref, float).reshape(-1, 3)
        n_c = q_ref.shape[0]                        # coefficient vectors (3 per node)
        t = np.zeros(n_c)
        t[0::3] = 1.0                               # a unit translation moves positions only
        C0 = q_ref.copy()
        C0[0::3] -= R0
        self.C0 = C0 @ A0                           # in the frame: A0^T (x - R0), A0^T r_u
        if self.n or len(markers):
            model = ShellModel.from_element(element)
            model.clamp(interface)
            for nodes in markers:             # Craig-Bampton: every interface clamped
                model.clamp(nodes)
            n_free = model._reduction.shape[1]
            if len(markers) and self.n >= n_free:
                # every node on an interface but a few: the constraint modes carry the shell
                log.warning("%s: %d normal modes instead of %d (%d free coordinates between the "
                            "interfaces)", name, max(n_free - 1, 0), self.n, n_free)
                self.n = max(n_free - 1, 0)
            if self.n and self.n >= n_free:
                raise InputError(f"n_modes: at most {n_free - 1} (the shell clamped on its interface has "
                                 f"{n_free} degrees of freedom), got {self.n}")
            freqs, shapes = model.modes(self.n) if self.n else (np.zeros(0), np.zeros((0, element.n_dof)))
            self.omega2 = (2.0 * np.pi * freqs) ** 2
            if len(markers):
                self.omega2, shapes = _ritz_with_markers(element, interface, markers, shapes)
                self.n = len(self.omega2)
            Phi = shapes.reshape(self.n, n_c, 3) @ A0      # frame components
        else:
            self.omega2 = np.zeros(0)
            Phi = np.zeros((0, n_c, 3))
        self.Phi = Phi
        Ms = sp.csr_matrix(element.scalar_mass_matrix)
        self.mass = float(t @ (Ms @ t))
        MsC0 = Ms @ self.C0                                 # (n_c, 3)
        MsPhi = np.stack([Ms @ P for P in Phi]) if self.n else np.zeros((0, n_c, 3))
        self.s0 = self.C0.T @ (Ms @ t)                      # (3,)
        self.S_phi = np.stack([P.T @ (Ms @ t) for P in Phi], axis=1) if self.n else np.zeros((3, 0))
        self.U0 = self.C0.T @ MsC0                          # (3, 3)
        self.B = np.stack([self.C0.T @ MP for MP in MsPhi]) if self.n else np.zeros((0, 3, 3))
        self.X = (np.einsum("kci,lcj->klij", Phi, MsPhi) if self.n else np.zeros((0, 0, 3, 3)))
        self.M_ee = np.trace(self.X, axis1=2, axis2=3) if self.n else np.zeros((0, 0))
        self.K_cross = _axial(self.X) if self.n else np.zeros((0, 0, 3))   # [l, k] = int Phi_l x Phi_k
        # the same arrays laid out for matrix products over eta (the residual's hot path)
        k = self.n
        self._X_l = np.ascontiguousarray(np.swapaxes(self.X, 0, 1).reshape(k, 9 * k)) if k else np.zeros((0, 0))
        self._B_sym = (self.B + np.swapaxes(self.B, 1, 2)).reshape(k, 9)
        self._B_t = np.swapaxes(self.B, 1, 2)
        # the body's arrays as the compiled residual and tangents take them (contiguous)
        c = lambda a, shape: np.ascontiguousarray(a, dtype=float).reshape(shape)
        self._kernel_args = (self.mass, self.s0, c(self.S_phi, (3, k)), c(self._B_t, (k, 3, 3)),
                             self._X_l, self.U0, self._B_sym, c(self.M_ee, (k, k)),
                             c(self.K_cross, (k, k, 3)), self.omega2, self.damping)

    # ------------------------------------------------------------------ kinematics
    def marker_maps(self, nodes):
        """The rigid marker of node set ``nodes`` in the frame: its reference point ``c (3,)``
        (the nodes' centroid), and the linear maps of ``eta`` to its displacement ``P (3, n_m)``
        (the nodes' mean displacement) and its small rotation ``Theta (3, n_m)`` (the mean of
        each node's least-squares rotation of its two slopes, ``dr_a = omega x r_a``)."""
        nodes = np.asarray(nodes, dtype=np.int64)
        c = self.C0[3 * nodes].mean(axis=0)
        if not self.n:
            return c, np.zeros((3, 0)), np.zeros((3, 0))
        P = self.Phi[:, 3 * nodes, :].mean(axis=1).T
        Theta = np.zeros((3, self.n))
        for i in nodes:
            ru, rv = self.C0[3 * i + 1], self.C0[3 * i + 2]
            W = np.linalg.pinv(np.vstack([-_skew(ru), -_skew(rv)]))            # (3, 6)
            Theta += W @ np.vstack([self.Phi[:, 3 * i + 1, :].T, self.Phi[:, 3 * i + 2, :].T])
        return c, P, Theta / len(nodes)

    def coefficients(self, eta) -> np.ndarray:
        """``C(eta) (n_c, 3)`` in the frame."""
        if not self.n:
            return self.C0.copy()
        return self.C0 + (np.asarray(eta, float) @ self.Phi.reshape(self.n, -1)).reshape(self.C0.shape)

    def ancf_coordinates(self, x_frame, eta) -> np.ndarray:
        """The shell's equivalent ANCF coordinates ``(n_dof,)`` (global) at frame pose ``(R, p)``
        and modal coordinates ``eta``: positions ``R + A u``, slopes ``A u_,a``."""
        A = rotation_matrix(x_frame[3:7])
        c = self.coefficients(eta) @ A.T
        c[0::3] += x_frame[:3]
        return c.ravel()

    @property
    def gdofs(self) -> np.ndarray:
        """Global coordinates of the body's equations: the frame's (R, p), then eta (cached for
        the offsets a compile assigned)."""
        key = (self.frame.offset, self.offset)
        cached = getattr(self, "_gdofs", None)
        if cached is None or cached[0] != key:
            cached = (key, np.r_[key[0] + np.arange(7), key[1] + np.arange(self.n)].astype(np.int64))
            self._gdofs = cached
        return cached[1]

    def _invariants(self, eta):
        """``S (B, 3)``, ``J (B, 3, 3)``, ``P (B, k, 3, 3)``, ``M_we (B, k, 3)`` at modal
        coordinates ``eta (B, k)`` (see the module docstring)."""
        S = self.s0 + eta @ self.S_phi.T
        B, k = eta.shape
        Pe = (eta @ self._X_l).reshape(B, k, 3, 3)          # sum_l eta_l X[k, l]
        P = self._B_t[None] + Pe                            # Phi_k^T M_s C
        U = (self.U0 + (eta @ self._B_sym).reshape(B, 3, 3)
             + np.einsum("bk,bkij->bij", eta, Pe))          # + sum_kl eta_k eta_l X[k, l]
        J = np.trace(U, axis1=1, axis2=2)[:, None, None] * np.eye(3) - U
        return S, J, P, _axial(np.swapaxes(P, 2, 3))

    def mass_matrix(self, x):
        """``M (7 + n_m, 7 + n_m)`` over (R, p, eta) of the shell's material (the frame body's own
        mass is the frame's). The energy and momenta need only ``M v`` (:meth:`mass_times`)."""
        p, eta = x[3:7], x[7:]
        A, G = rotation_matrix(p), G_matrix(p)
        S, J, _, M_we = (a[0] for a in self._invariants(eta[None]))
        M_we = M_we.T                                   # (3, k)
        T = 2.0 * G                                     # w = T p'
        n = 7 + self.n
        M = np.zeros((n, n))
        M[:3, :3] = self.mass * np.eye(3)
        M[:3, 3:7] = -A @ _skew(S) @ T
        M[:3, 7:] = A @ self.S_phi
        M[3:7, 3:7] = T.T @ J @ T
        M[3:7, 7:] = T.T @ M_we
        M[7:, 7:] = self.M_ee
        M[3:7, :3] = M[:3, 3:7].T
        M[7:, :3] = M[:3, 7:].T
        M[7:, 3:7] = M[3:7, 7:].T
        return M

    def residual(self, x, v, a) -> np.ndarray:
        """The residual at one state (:meth:`batch_residual`'s terms, compiled:
        :mod:`petalsim.mbs._hybrid_numba`)."""
        out = np.empty(7 + self.n)
        hybrid_residual(np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(v, dtype=float),
                       np.ascontiguousarray(a, dtype=float), *self._kernel_args, out)
        return out

    def batch_residual(self, X, V, Acc) -> np.ndarray:
        """The residual (inertial, elastic and damping terms) at ``B`` states at once:
        ``X, V, Acc (B, 7 + n_m)`` -> ``(B, 7 + n_m)`` (the tangents' differences in one call)."""
        p, eta, pd, etad = X[:, 3:7], X[:, 7:], V[:, 3:7], V[:, 7:]
        A, G = rotation_matrix(p), G_matrix(p)
        S, J, P, M_we = self._invariants(eta)
        w = 2.0 * np.einsum("bij,bj->bi", G, pd)
        wd = 2.0 * np.einsum("bij,bj->bi", G, Acc[:, 3:7])
        Rdd_b = np.einsum("bji,bj->bi", A, Acc[:, :3])                         # A^T R''
        Sphi_ed = etad @ self.S_phi.T
        out = np.empty_like(X)
        out[:, :3] = self.mass * Acc[:, :3] + np.einsum(
            "bij,bj->bi", A, _bcross(wd, S) + Acc[:, 7:] @ self.S_phi.T
            + _bcross(w, _bcross(w, S)) + 2.0 * _bcross(w, Sphi_ed))
        trP = np.trace(P, axis1=2, axis2=3)                                    # (B, k)
        nbar = (_bcross(S, Rdd_b) + np.einsum("bij,bj->bi", J, wd) + np.einsum("bki,bk->bi", M_we, Acc[:, 7:])
                + _bcross(w, np.einsum("bij,bj->bi", J, w))
                + 2.0 * (np.einsum("bk,bk->b", etad, trP)[:, None] * w - np.einsum("bk,bkij,bj->bi", etad, P, w)))
        out[:, 3:7] = 2.0 * np.einsum("bji,bj->bi", G, nbar)
        if self.n:
            out[:, 7:] = (Rdd_b @ self.S_phi + np.einsum("bki,bi->bk", M_we, wd) + Acc[:, 7:] @ self.M_ee.T
                          + np.einsum("bi,bkij,bj->bk", w, P, w) - np.einsum("bi,bi->b", w, w)[:, None] * trP
                          + 2.0 * np.einsum("bi,lki,bl->bk", w, self.K_cross, etad)
                          + self.omega2 * (eta + self.damping * etad))
        return out

    def tangents(self, x, v, a, g=None):
        """``K = d(residual - gravity force)/dx``, ``C = d(residual)/dv`` by central differences,
        all in one batched evaluation (the terms are polynomials of the coordinates: quadratic in
        the velocities, so the velocity differences are exact; steps 1e-6 of each coordinate's
        scale for the positions); ``g (3,)`` the gravity, if any."""
        n = 7 + self.n
        h, hv = self._fd_steps(v)
        if g is None or not np.any(g):                 # no gravity: the compiled differences
            K, C = np.empty((n, n)), np.empty((n, n))
            hybrid_tangents(np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(v, dtype=float),
                           np.ascontiguousarray(a, dtype=float), h, hv, *self._kernel_args, K, C)
            return K, C
        return self._batched_tangents(x, v, a, g, h, hv)

    def _fd_steps(self, v):
        """Difference steps of :meth:`tangents`: positions 1e-6 of each coordinate's scale,
        velocities the scale (or the speed)."""
        n = 7 + self.n
        scale = np.ones(n)
        scale[:3] = max(1e-3, float(np.abs(self.C0[0::3]).max()))
        scale[7:] = 1e-3 * np.sqrt(self.mass) * scale[0] if self.n else 1.0
        return 1e-6 * scale, np.maximum(scale, np.abs(v))

    def _batched_tangents(self, x, v, a, g, h, hv):
        """:meth:`tangents` from one batched :meth:`batch_residual` call (with gravity)."""
        n = 7 + self.n
        E = np.eye(n)
        X = np.concatenate([x + E * h[:, None], x - E * h[:, None], np.repeat(x[None], 2 * n, axis=0)])
        V = np.concatenate([np.repeat(v[None], 2 * n, axis=0), v + E * hv[:, None], v - E * hv[:, None]])
        Acc = np.concatenate([np.repeat(a[None], 2 * n, axis=0), np.zeros((2 * n, n))])
        r = self.batch_residual(X, V, Acc)
        if g is not None and np.any(g):
            r[:2 * n] -= self.batch_gravity(X[:2 * n], g)
        K = ((r[:n] - r[n:2 * n]) / (2 * h[:, None])).T
        C = ((r[2 * n:3 * n] - r[3 * n:]) / (2 * hv[:, None])).T
        return K, C

    # ------------------------------------------------------------------ diagnostics
    def mass_times(self, x, v) -> np.ndarray:
        """``M(x) v`` without forming ``M``: the residual at ``(x, 0, v)`` (no velocity terms,
        acceleration ``v``) less its stiffness term ``omega^2 eta`` (one compiled call)."""
        out = self.residual(x, np.zeros(7 + self.n), v)
        out[7:] -= self.omega2 * np.asarray(x, dtype=float)[7:]
        return out

    def kinetic_energy(self, x, v) -> float:
        return 0.5 * float(v @ self.mass_times(x, v))

    def strain_energy(self, x) -> float:
        eta = x[7:]
        return 0.5 * float(self.omega2 @ (eta * eta))

    def momenta(self, x, v):
        """Linear and angular momentum (about the origin) of the shell's material."""
        # M v: rows 0-2 the momentum P; rows 3-6 are 2 G^T h with h = S x A^T R' + J w +
        # M_we^T eta' the angular momentum about the frame origin in frame components, and
        # G G^T = |p|^2 I gives h back
        Mv = self.mass_times(x, v)
        P = Mv[:3]
        p = x[3:7]
        h = G_matrix(p) @ Mv[3:7] / (2.0 * float(p @ p))
        return P, _cross(x[:3], P) + rotation_matrix(p) @ h

    def gravity_force(self, x, g) -> np.ndarray:
        """Generalized gravity force ``(7 + n_m,)`` of the shell's material for ``g (3,)``."""
        return self.batch_gravity(x[None], g)[0]

    def batch_gravity(self, X, g) -> np.ndarray:
        """:meth:`gravity_force` at ``B`` states ``X (B, 7 + n_m)``."""
        A, G = rotation_matrix(X[:, 3:7]), G_matrix(X[:, 3:7])
        S = self.s0 + X[:, 7:] @ self.S_phi.T
        gb = np.einsum("bji,j->bi", A, np.asarray(g, float))
        return np.concatenate([np.broadcast_to(self.mass * np.asarray(g, float), (len(X), 3)),
                               2.0 * np.einsum("bji,bj->bi", G, _bcross(S, gb)), gb @ self.S_phi], axis=1)

    def mass_moment(self, x):
        A = rotation_matrix(x[3:7])
        S = self.s0 + self.S_phi @ x[7:]
        return self.mass, self.mass * x[:3] + A @ S


def _ritz_with_markers(element, interface, markers, modes):
    """Natural modes of the shell clamped on ``interface`` in the span of ``modes (n, n_dof)`` and
    the static shapes of a unit rigid motion (three translations, three rotations about the
    centroid) of each marker's nodes: ``(omega^2 (k,), shapes (k, n_dof))``, mass normalized."""
    q = np.asarray(element.q_ref, float).reshape(-1, 3, 3)       # node, (r, r_u, r_v), xyz
    _, K = element.internal_force_and_tangent(element.q_ref)
    K = sp.csr_matrix(K)
    M = sp.csr_matrix(element.mass_matrix)
    shapes = []
    for nodes in markers:
        nodes = np.asarray(nodes, dtype=np.int64)
        centre = q[nodes, 0].mean(axis=0)
        for j in range(6):
            u = np.zeros((q.shape[0], 3, 3))
            e = np.eye(3)[j % 3]
            if j < 3:
                u[nodes, 0] = e
            else:
                u[nodes, 0] = np.cross(e, q[nodes, 0] - centre)
                u[nodes, 1:] = np.cross(e, q[nodes, 1:])
            shapes.append(u.ravel())
    U = np.array(shapes)                                             # (6 m, n_dof): prescribed parts
    pres = np.zeros((q.shape[0], 9), dtype=bool)        # prescribed: every interface's coordinates
    pres[np.concatenate([np.asarray(interface, dtype=np.int64)] + [np.asarray(m, dtype=np.int64) for m in markers])] = True
    pres = pres.ravel()
    free = ~pres
    if free.any():                                   # else every node is on an interface
        lu = spla.splu(K[free][:, free].tocsc())
        U[:, free] = -lu.solve(np.asarray((K[free][:, pres] @ U[:, pres].T))).T
    B = np.vstack([modes, U])
    Mr, Kr = B @ (M @ B.T), B @ (K @ B.T)
    Mr, Kr = 0.5 * (Mr + Mr.T), 0.5 * (Kr + Kr.T)
    d, V = np.linalg.eigh(Mr)                    # drop directions the basis repeats
    keep = d > 1e-10 * d.max()
    T = V[:, keep] / np.sqrt(d[keep])
    w2, Z = sla.eigh(T.T @ Kr @ T)
    return np.clip(w2, 0.0, None), (B.T @ (T @ Z)).T


def frame_pose(R, A) -> np.ndarray:
    return np.concatenate([np.asarray(R, float), quaternion_from_matrix(np.asarray(A, float))])
