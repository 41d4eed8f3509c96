"""Numba kernel of a hybrid-coordinate body's residual at one state.

The terms of :meth:`petalsim.mbs.hybrid.HybridBody.batch_residual` (inertial with every coupling
and quadratic-velocity term, modal stiffness and damping), written as loops for one state: the
Newton iteration evaluates each body once per residual, where the array expressions spend far
more in NumPy's call overhead than in their few thousand flops. The batched NumPy form stays for the
finite-difference tangents (many states at once) and is the reference of the tests.

Euler parameters ``p = (e0, e)``: ``A(p) = (e0^2 - e.e) I + 2 e e^T + 2 e0 [e]x`` (the homogeneous
quadratic form of :func:`petalsim.mbs.rotation.rotation_matrix`, exact off the unit sphere too)
and ``G(p) = [-e, e0 I - [e]x]``.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, nogil=True)
def _rot(p, A, G):  # pragma: no cover - compiled
    e0, e1, e2, e3 = p[0], p[1], p[2], p[3]
    d = e0 * e0 - (e1 * e1 + e2 * e2 + e3 * e3)
    A[0, 0] = d + 2 * e1 * e1
    A[1, 1] = d + 2 * e2 * e2
    A[2, 2] = d + 2 * e3 * e3
    A[0, 1] = 2 * (e1 * e2 - e0 * e3)
    A[1, 0] = 2 * (e1 * e2 + e0 * e3)
    A[0, 2] = 2 * (e1 * e3 + e0 * e2)
    A[2, 0] = 2 * (e1 * e3 - e0 * e2)
    A[1, 2] = 2 * (e2 * e3 - e0 * e1)
    A[2, 1] = 2 * (e2 * e3 + e0 * e1)
    G[0, 0], G[0, 1], G[0, 2], G[0, 3] = -e1, e0, e3, -e2
    G[1, 0], G[1, 1], G[1, 2], G[1, 3] = -e2, -e3, e0, e1
    G[2, 0], G[2, 1], G[2, 2], G[2, 3] = -e3, e2, -e1, e0


@njit(cache=True, fastmath=False, nogil=True, inline="always")
def _cross(a, b, out):  # pragma: no cover - compiled
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True, fastmath=False, nogil=True)
def hybrid_residual(x, v, acc, mass, s0, S_phi, B_t, X_l, U0, B_sym, M_ee, K_cross, omega2,
                   damping, out):  # pragma: no cover - compiled
    """``out (7 + k,)``: the residual of :meth:`HybridBody.batch_residual` at one state."""
    k = S_phi.shape[1]
    A = np.empty((3, 3))
    G = np.empty((3, 4))
    _rot(x[3:7], A, G)
    eta, etad, acce = x[7:], v[7:], acc[7:]
    S = s0.copy()
    Sed = np.zeros(3)
    Se_acc = np.zeros(3)
    for i in range(3):
        for j in range(k):
            S[i] += S_phi[i, j] * eta[j]
            Sed[i] += S_phi[i, j] * etad[j]
            Se_acc[i] += S_phi[i, j] * acce[j]
    P = B_t.copy()                                   # (k, 3, 3)
    U = U0.copy()
    for c in range(k):
        for ij in range(9):
            s = 0.0
            for m in range(k):
                s += eta[m] * X_l[m, 9 * c + ij]
            P[c, ij // 3, ij % 3] += s
            U[ij // 3, ij % 3] += eta[c] * s
    for ij in range(9):
        s = 0.0
        for m in range(k):
            s += eta[m] * B_sym[m, ij]
        U[ij // 3, ij % 3] += s
    tr = U[0, 0] + U[1, 1] + U[2, 2]
    J = -U
    for i in range(3):
        J[i, i] += tr
    M_we = np.empty((k, 3))
    trP = np.empty(k)
    for c in range(k):
        M_we[c, 0] = P[c, 2, 1] - P[c, 1, 2]
        M_we[c, 1] = P[c, 0, 2] - P[c, 2, 0]
        M_we[c, 2] = P[c, 1, 0] - P[c, 0, 1]
        trP[c] = P[c, 0, 0] + P[c, 1, 1] + P[c, 2, 2]
    w = np.zeros(3)
    wd = np.zeros(3)
    Rdd_b = np.zeros(3)
    for i in range(3):
        for j in range(4):
            w[i] += 2.0 * G[i, j] * v[3 + j]
            wd[i] += 2.0 * G[i, j] * acc[3 + j]
        for j in range(3):
            Rdd_b[i] += A[j, i] * acc[j]
    t1, t2, t3 = np.empty(3), np.empty(3), np.empty(3)
    # translation rows: m R'' + A (wd x S + S_phi eta'' + w x (w x S) + 2 w x S_phi eta')
    _cross(wd, S, t1)
    _cross(w, S, t2)
    _cross(w, t2, t3)
    _cross(w, Sed, t2)
    body = np.empty(3)
    for i in range(3):
        body[i] = t1[i] + Se_acc[i] + t3[i] + 2.0 * t2[i]
    for i in range(3):
        out[i] = mass * acc[i] + A[i, 0] * body[0] + A[i, 1] * body[1] + A[i, 2] * body[2]
    # rotation rows: 2 G^T nbar
    Jw = np.empty(3)
    for i in range(3):
        Jw[i] = J[i, 0] * w[0] + J[i, 1] * w[1] + J[i, 2] * w[2]
    _cross(S, Rdd_b, t1)
    _cross(w, Jw, t2)
    ed_tr = 0.0
    for c in range(k):
        ed_tr += etad[c] * trP[c]
    nbar = np.empty(3)
    for i in range(3):
        s = t1[i] + J[i, 0] * wd[0] + J[i, 1] * wd[1] + J[i, 2] * wd[2] + t2[i] + 2.0 * ed_tr * w[i]
        for c in range(k):
            s += M_we[c, i] * acce[c] - 2.0 * etad[c] * (P[c, i, 0] * w[0] + P[c, i, 1] * w[1] + P[c, i, 2] * w[2])
        nbar[i] = s
    for j in range(4):
        out[3 + j] = 2.0 * (G[0, j] * nbar[0] + G[1, j] * nbar[1] + G[2, j] * nbar[2])
    # modal rows
    ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    for c in range(k):
        s = 0.0
        for i in range(3):
            s += S_phi[i, c] * Rdd_b[i] + M_we[c, i] * wd[i]
            s += w[i] * (P[c, i, 0] * w[0] + P[c, i, 1] * w[1] + P[c, i, 2] * w[2])
        for m in range(k):
            s += M_ee[c, m] * acce[m]
            s += 2.0 * etad[m] * (w[0] * K_cross[m, c, 0] + w[1] * K_cross[m, c, 1] + w[2] * K_cross[m, c, 2])
        out[7 + c] = s - ww * trP[c] + omega2[c] * (eta[c] + damping * etad[c])


@njit(cache=True, fastmath=False, nogil=True)
def weld_first(x, C, L, Te, Tb, val, jac):  # pragma: no cover - compiled
    """Values ``val (6,)`` and Jacobian ``jac (6, n)`` of :class:`HybridWeld`'s equations (the
    first-order part of :meth:`HybridWeld.jet`): local coordinates body 0:7, frame 7:14, eta 14:.
    ``Te (3, 3, 4, 4)``, ``Tb (4, 3, 4, 4)``: ``d^2(A(p) s)/dp^2`` of the unit vectors and of the
    body's carried vectors; ``C (4, 3)``, ``L (4, 3, n_m)``: the frame's carried vectors."""
    n = jac.shape[1]
    nm = n - 14
    pb, pf, eta = x[3:7], x[10:14], x[14:]
    Jb = np.zeros((4, 3, 4))
    Jf = np.zeros((4, 3, 4))
    vb = np.zeros((4, 3))
    vf = np.zeros((4, 3))
    U = np.empty((4, 3))
    for v in range(4):
        for a in range(3):
            s = C[v, a]
            for m in range(nm):
                s += L[v, a, m] * eta[m]
            U[v, a] = s
    for v in range(4):
        for a in range(3):
            for b in range(4):
                sb = 0.0
                sf = 0.0
                for c in range(4):
                    sb += Tb[v, a, b, c] * pb[c]
                    t = U[v, 0] * Te[0, a, b, c] + U[v, 1] * Te[1, a, b, c] + U[v, 2] * Te[2, a, b, c]
                    sf += t * pf[c]
                Jb[v, a, b] = sb
                Jf[v, a, b] = sf
            s1 = 0.0
            s2 = 0.0
            for b in range(4):
                s1 += Jb[v, a, b] * pb[b]
                s2 += Jf[v, a, b] * pf[b]
            vb[v, a] = 0.5 * s1
            vf[v, a] = 0.5 * s2
    for a in range(3):
        vb[0, a] += x[a]
        vf[0, a] += x[7 + a]
    # A_f = rotation matrix of pf: column j of A_f is A(pf) e_j = 0.5 (Te[j] pf) . pf
    Af = np.empty((3, 3))
    for a in range(3):
        for j in range(3):
            s = 0.0
            for b in range(4):
                for c in range(4):
                    s += Te[j, a, b, c] * pf[b] * pf[c]
            Af[a, j] = 0.5 * s
    AL = np.zeros((4, 3, nm))
    for v in range(4):
        for a in range(3):
            for m in range(nm):
                AL[v, a, m] = Af[a, 0] * L[v, 0, m] + Af[a, 1] * L[v, 1, m] + Af[a, 2] * L[v, 2, m]
    jac[:, :] = 0.0
    for a in range(3):
        val[a] = vb[0, a] - vf[0, a]
        jac[a, a] = 1.0
        jac[a, 7 + a] = -1.0
        for b in range(4):
            jac[a, 3 + b] = Jb[0, a, b]
            jac[a, 10 + b] = -Jf[0, a, b]
        for m in range(nm):
            jac[a, 14 + m] = -AL[0, a, m]
    for r in range(3):
        i = r + 1
        j = (r + 1) % 3 + 1                       # pairs (1, 2), (2, 3), (3, 1)
        s = 0.0
        for a in range(3):
            s += vb[i, a] * vf[j, a]
        val[3 + r] = s
        for b in range(4):
            sf = 0.0
            sb = 0.0
            for a in range(3):
                sf += vb[i, a] * Jf[j, a, b]
                sb += vf[j, a] * Jb[i, a, b]
            jac[3 + r, 10 + b] = sf
            jac[3 + r, 3 + b] = sb
        for m in range(nm):
            s = 0.0
            for a in range(3):
                s += vb[i, a] * AL[j, a, m]
            jac[3 + r, 14 + m] = s


@njit(cache=True, fastmath=False, nogil=True)
def hybrid_tangents(x, v, acc, h, hv, mass, s0, S_phi, B_t, X_l, U0, B_sym, M_ee, K_cross, omega2,
                   damping, K, C):  # pragma: no cover - compiled
    """``K = d(residual)/dx`` and ``C = d(residual)/dv`` by central differences of
    :func:`hybrid_residual` (steps ``h``, ``hv`` per coordinate), written into ``K, C (n, n)``:
    the terms of :meth:`HybridBody.tangents` without gravity, one state at a time."""
    n = x.shape[0]
    rp = np.empty(n)
    rm = np.empty(n)
    xp = x.copy()
    vp = v.copy()
    for j in range(n):
        xp[j] = x[j] + h[j]
        hybrid_residual(xp, v, acc, mass, s0, S_phi, B_t, X_l, U0, B_sym, M_ee, K_cross, omega2, damping, rp)
        xp[j] = x[j] - h[j]
        hybrid_residual(xp, v, acc, mass, s0, S_phi, B_t, X_l, U0, B_sym, M_ee, K_cross, omega2, damping, rm)
        xp[j] = x[j]
        for i in range(n):
            K[i, j] = (rp[i] - rm[i]) / (2.0 * h[j])
        vp[j] = v[j] + hv[j]
        hybrid_residual(x, vp, acc, mass, s0, S_phi, B_t, X_l, U0, B_sym, M_ee, K_cross, omega2, damping, rp)
        vp[j] = v[j] - hv[j]
        hybrid_residual(x, vp, acc, mass, s0, S_phi, B_t, X_l, U0, B_sym, M_ee, K_cross, omega2, damping, rm)
        vp[j] = v[j]
        for i in range(n):
            C[i, j] = (rp[i] - rm[i]) / (2.0 * hv[j])
