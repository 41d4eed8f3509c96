"""Numba kernel of the ANCF thin shell: forces (elastic + Kelvin-Voigt damping), tangent and
CSR scatter in one pass over the elements (one compiled pass: its helpers must live in one module).

The algebra of :func:`petalsim.elements.shell_numpy.element_forces`, as loops on
small fixed-size arrays that stay in cache. Per element:

1. ``g = S c`` (and ``g_v = S v`` when damped) at all points, ``S (n_qp, 5, 12)`` the element's
   chart-derivative shape rows (through their transpose ``ST``, whose inner loop is contiguous);
2. pointwise membrane metric ``X`` and curvature ``b``; the assumed membrane strain
   ``X_bar = P X`` (one ``n_qp x n_qp`` product; ``P`` is the identity for compatible strains);
3. strains, resultants ``ABD e + beta ABD e_dot`` and the force weights; the membrane weights go
   back through ``P`` (self-adjoint in the weighted inner product), then ``f = S^T fg``;
4. tangent (undamped): nine rows per point in ``B (9 n_qp, 36)`` (membrane strains, curvatures and
   ``da = d(r_u x r_v)``), scaled by ``sqrt(wdA)``, point-minor so that ``ABD B`` is one product
   per element; the membrane rows are the raw ``dX/dq`` rows of every point projected by ``P``;
   ``K = B^T (D B)`` (one BLAS product) plus ``M kron I3`` (membrane forces) and the ``[rho]x``
   coupling of ``r_u, r_v``, symmetrized exactly and added into the CSR data.

The force path's small products are loops, not ``np.dot``: at these sizes a BLAS call costs
about twice its arithmetic. ``fastmath=False`` but for the reassociated dot products of
``S^T F`` (:func:`_dots3`): results agree with the reference to round-off (tests).
``error_model="numpy"``: a degenerate configuration gives inf/nan, which a Newton solver treats
as divergence.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, nogil=True, error_model="numpy", inline="always")
def _metric_point(g, Aref, e, q, Xr):  # pragma: no cover - compiled
    """At point ``q`` of element ``e``, from ``g (5, 3)`` = (r_u, r_v, r_uu, r_vv, r_uv): the
    metric change ``Xr[q] = (r_u.r_u, r_v.r_v, r_u.r_v) - Aref[e, q]``; returns ``|r_u x r_v|``
    and the unit normal."""
    r10, r11, r12 = g[0, 0], g[0, 1], g[0, 2]
    r20, r21, r22 = g[1, 0], g[1, 1], g[1, 2]
    a0 = r11 * r22 - r12 * r21
    a1 = r12 * r20 - r10 * r22
    a2 = r10 * r21 - r11 * r20
    L = np.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    Xr[q, 0] = (r10 * r10 + r11 * r11 + r12 * r12) - Aref[e, q, 0]
    Xr[q, 1] = (r20 * r20 + r21 * r21 + r22 * r22) - Aref[e, q, 1]
    Xr[q, 2] = (r10 * r20 + r11 * r21 + r12 * r22) - Aref[e, q, 2]
    return L, a0 / L, a1 / L, a2 / L


@njit(cache=True, fastmath=False, nogil=True, error_model="numpy", inline="always")
def _rows3(A, B, out):  # pragma: no cover - compiled
    """``out (m, 3) = A (m, k) B (k, 3)`` as loops (the membrane projections and the energy
    kernel's products: at these sizes the call into BLAS costs more than the arithmetic)."""
    m, k = A.shape
    for i in range(m):
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for j in range(k):
            s = A[i, j]
            a0 += s * B[j, 0]
            a1 += s * B[j, 1]
            a2 += s * B[j, 2]
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


@njit(cache=True, fastmath=False, nogil=True, error_model="numpy", inline="always")
def _rows3_t(AT, B, out, OT):  # pragma: no cover - compiled
    """``out (m, 3) = A B`` from ``AT (k, m) = A^T`` and ``B (k, 3)``, through ``OT (3, m)``:
    the loop over ``m`` runs along contiguous memory, so that it vectorizes."""
    k, m = AT.shape
    for c in range(3):
        for i in range(m):
            OT[c, i] = 0.0
    for j in range(k):
        b0, b1, b2 = B[j, 0], B[j, 1], B[j, 2]
        row = AT[j]
        for i in range(m):
            s = row[i]
            OT[0, i] += s * b0
            OT[1, i] += s * b1
            OT[2, i] += s * b2
    for i in range(m):
        out[i, 0] = OT[0, i]
        out[i, 1] = OT[1, i]
        out[i, 2] = OT[2, i]


@njit(cache=True, fastmath={"reassoc", "contract"}, nogil=True, error_model="numpy")
def _dots3(AT, BT, out):  # pragma: no cover - compiled
    """``out (m, 3) = A^T B`` from ``AT (m, k)`` and ``BT (3, k) = B^T``: contiguous dot
    products, reassociated so that they vectorize (the sums differ from the sequential ones by
    round-off only)."""
    m, k = AT.shape
    for i in range(m):
        for c in range(3):
            acc = 0.0
            for j in range(k):
                acc += AT[i, j] * BT[c, j]
            out[i, c] = acc


@njit(cache=True, fastmath=False, nogil=True, error_model="numpy")
def shell_kernel(qc, vc, betas, elastic, ecoef, S, ST, wdA, Tm, Aref, Bref, P, abd, tangent,
                 fe_out, data, scatter):  # pragma: no cover - compiled
    """Add element forces to ``fe_out (n_el, 36)`` (edofs order) and, if ``tangent``, the element
    tangents to ``data[scatter[e, 36 i + j]]`` (``i, j`` in edofs order, ``3 k + c``).

    ``ST (n_el, 12, 5 n_qp)``: ``S`` with each element's rows transposed (the layout of the force
    path's products). ``qc``/``vc (n_coef, 3)``: coefficient vectors of the coordinates and velocities; ``betas
    (n_el,)`` Kelvin-Voigt coefficients [s] (0: undamped); ``elastic`` 1.0 or 0.0 (damping force
    alone). The tangent is the elastic one (pass ``betas = 0`` with ``tangent``).
    """
    n_el, nq = wdA.shape
    n12 = ecoef.shape[1]          # run-time trip counts: LLVM vectorizes these loops
    n36 = fe_out.shape[1]
    ce = np.empty((12, 3))
    ve = np.empty((12, 3))
    FGT = np.empty((3, nq * 5))       # force weights, (c, 5 q + d)
    GT = np.empty((3, nq * 5))
    fe = np.empty((12, 3))
    G = np.empty((nq * 5, 3))
    GV_ = np.empty((nq * 5, 3))       # (GV and Xdb alias G and Xr when undamped)
    Xb = np.empty((nq, 3))
    Xdb_ = np.empty((nq, 3))
    NPh = np.empty((nq, 3))
    Xr = np.empty((nq, 3))
    Xd = np.empty((nq, 3))
    bq = np.empty((nq, 3))
    bdq = np.empty((nq, 3))
    Lq = np.empty(nq)
    Nq = np.empty((nq, 3))
    NP = np.empty((nq, 3))
    MP = np.empty((nq, 3))
    e_ = np.empty(6)
    ed = np.empty(6)
    sig = np.empty(6)
    BXr = np.empty((3, nq, 36))      # raw dX/dq rows, (c, k) layout
    Bst = np.empty((nq * 9, 36))
    DBst = np.empty((nq * 9, 36))
    mu = np.empty(12)
    S01 = np.empty((2 * nq, 12))
    W01 = np.empty((2 * nq, 12))
    Xc = np.empty((nq, 36))
    K = np.empty((36, 36))
    M = np.empty((12, 12))
    Wm = np.empty((12, 36))
    Dm = np.empty((6, 6))
    u = np.zeros((9, 3, 3))          # bending and da rows: multiply S_u, S_v and beta rows
    beta = np.zeros((9, 12))
    for e in range(n_el):
        damped = betas[e] > 0.0
        for k in range(12):
            node = ecoef[e, k]
            for c in range(3):
                ce[k, c] = qc[node, c]
                if damped:
                    ve[k, c] = vc[node, c]
        _rows3_t(ST[e], ce, G, GT)                       # r_u, r_v, r_uu, r_vv, r_uv per point
        if damped:
            GV = GV_
            _rows3_t(ST[e], ve, GV, GT)
        else:
            GV = G
        # ---- pass 1: metric, curvature (and their rates) at every point
        for q in range(nq):
            g = G[5 * q:5 * q + 5]
            L, n0, n1, n2 = _metric_point(g, Aref, e, q, Xr)
            r10, r11, r12 = g[0, 0], g[0, 1], g[0, 2]
            r20, r21, r22 = g[1, 0], g[1, 1], g[1, 2]
            Lq[q] = L
            Nq[q, 0], Nq[q, 1], Nq[q, 2] = n0, n1, n2
            for m in range(3):
                bq[q, m] = (g[2 + m, 0] * n0 + g[2 + m, 1] * n1 + g[2 + m, 2] * n2) - Bref[e, q, m]
            if damped:
                gv = GV[5 * q:5 * q + 5]
                d10, d11, d12 = gv[0, 0], gv[0, 1], gv[0, 2]
                d20, d21, d22 = gv[1, 0], gv[1, 1], gv[1, 2]
                Xd[q, 0] = 2.0 * (r10 * d10 + r11 * d11 + r12 * d12)
                Xd[q, 1] = 2.0 * (r20 * d20 + r21 * d21 + r22 * d22)
                Xd[q, 2] = (r10 * d20 + r11 * d21 + r12 * d22) + (r20 * d10 + r21 * d11 + r22 * d12)
                # n_dot = Pn (d1 x r2 + r1 x d2) / L
                ad0 = (d11 * r22 - d12 * r21) + (r11 * d22 - r12 * d21)
                ad1 = (d12 * r20 - d10 * r22) + (r12 * d20 - r10 * d22)
                ad2 = (d10 * r21 - d11 * r20) + (r10 * d21 - r11 * d20)
                na = n0 * ad0 + n1 * ad1 + n2 * ad2
                nd0, nd1, nd2 = (ad0 - na * n0) / L, (ad1 - na * n1) / L, (ad2 - na * n2) / L
                for m in range(3):
                    bdq[q, m] = (gv[2 + m, 0] * n0 + gv[2 + m, 1] * n1 + gv[2 + m, 2] * n2
                                 + g[2 + m, 0] * nd0 + g[2 + m, 1] * nd1 + g[2 + m, 2] * nd2)
        _rows3(P[e], Xr, Xb)                             # assumed membrane metric change
        if damped:
            Xdb = Xdb_
            _rows3(P[e], Xd, Xdb)
        else:
            Xdb = Xr
        # ---- pass 2: strains, resultants, force weights
        be = betas[e]
        for q in range(nq):
            for i in range(3):
                t0, t1, t2 = Tm[e, q, i, 0], Tm[e, q, i, 1], Tm[e, q, i, 2]
                e_[i] = 0.5 * (t0 * Xb[q, 0] + t1 * Xb[q, 1] + t2 * Xb[q, 2])
                e_[3 + i] = -(t0 * bq[q, 0] + t1 * bq[q, 1] + t2 * bq[q, 2])
                if damped:
                    ed[i] = 0.5 * (t0 * Xdb[q, 0] + t1 * Xdb[q, 1] + t2 * Xdb[q, 2])
                    ed[3 + i] = -(t0 * bdq[q, 0] + t1 * bdq[q, 1] + t2 * bdq[q, 2])
            for i in range(6):
                acc = 0.0
                accd = 0.0
                for j in range(6):
                    acc += abd[e, i, j] * e_[j]
                    if damped:
                        accd += abd[e, i, j] * ed[j]
                sig[i] = elastic * acc + be * accd
            for j in range(3):
                NP[q, j] = 0.5 * (Tm[e, q, 0, j] * sig[0] + Tm[e, q, 1, j] * sig[1] + Tm[e, q, 2, j] * sig[2])
                MP[q, j] = -(Tm[e, q, 0, j] * sig[3] + Tm[e, q, 1, j] * sig[4] + Tm[e, q, 2, j] * sig[5])
        _rows3(P[e], NP, NPh)                            # membrane weights of the pointwise X
        # ---- pass 3: force rows (and tangent rows) per point
        for q in range(nq):
            g = G[5 * q:5 * q + 5]
            w = wdA[e, q]
            L = Lq[q]
            r10, r11, r12 = g[0, 0], g[0, 1], g[0, 2]
            r20, r21, r22 = g[1, 0], g[1, 1], g[1, 2]
            n0, n1, n2 = Nq[q, 0], Nq[q, 1], Nq[q, 2]
            np0, np1, np2 = NPh[q, 0], NPh[q, 1], NPh[q, 2]
            mp0, mp1, mp2 = MP[q, 0], MP[q, 1], MP[q, 2]
            cv0 = mp0 * g[2, 0] + mp1 * g[3, 0] + mp2 * g[4, 0]
            cv1 = mp0 * g[2, 1] + mp1 * g[3, 1] + mp2 * g[4, 1]
            cv2 = mp0 * g[2, 2] + mp1 * g[3, 2] + mp2 * g[4, 2]
            nc = n0 * cv0 + n1 * cv1 + n2 * cv2
            rh0 = (cv0 - nc * n0) / L
            rh1 = (cv1 - nc * n1) / L
            rh2 = (cv2 - nc * n2) / L
            o5 = 5 * q
            FGT[0, o5 + 0] = w * (2 * np0 * r10 + np2 * r20 + (r21 * rh2 - r22 * rh1))
            FGT[1, o5 + 0] = w * (2 * np0 * r11 + np2 * r21 + (r22 * rh0 - r20 * rh2))
            FGT[2, o5 + 0] = w * (2 * np0 * r12 + np2 * r22 + (r20 * rh1 - r21 * rh0))
            FGT[0, o5 + 1] = w * (2 * np1 * r20 + np2 * r10 + (rh1 * r12 - rh2 * r11))
            FGT[1, o5 + 1] = w * (2 * np1 * r21 + np2 * r11 + (rh2 * r10 - rh0 * r12))
            FGT[2, o5 + 1] = w * (2 * np1 * r22 + np2 * r12 + (rh0 * r11 - rh1 * r10))
            FGT[0, o5 + 2] = (w * mp0) * n0
            FGT[1, o5 + 2] = (w * mp0) * n1
            FGT[2, o5 + 2] = (w * mp0) * n2
            FGT[0, o5 + 3] = (w * mp1) * n0
            FGT[1, o5 + 3] = (w * mp1) * n1
            FGT[2, o5 + 3] = (w * mp1) * n2
            FGT[0, o5 + 4] = (w * mp2) * n0
            FGT[1, o5 + 4] = (w * mp2) * n1
            FGT[2, o5 + 4] = (w * mp2) * n2
            if not tangent:
                continue

            s0q, s1q = S[e, q, 0], S[e, q, 1]
            s2q, s3q, s4q = S[e, q, 2], S[e, q, 3], S[e, q, 4]
            # ---- raw membrane rows dX_i/dq, (c, k) layout
            for c in range(3):
                x1c, x2c = g[0, c], g[1, c]
                o0 = BXr[0, q, 12 * c:12 * c + 12]
                o1 = BXr[1, q, 12 * c:12 * c + 12]
                o2 = BXr[2, q, 12 * c:12 * c + 12]
                for k in range(n12):
                    o0[k] = 2.0 * x1c * s0q[k]
                    o1[k] = 2.0 * x2c * s1q[k]
                    o2[k] = x1c * s1q[k] + x2c * s0q[k]
            # ---- bending rows: rho_k = Pn r_{2+k} / L; sigma_j = sum_m Tm[j, m] rho_m
            for j in range(3):
                s0 = 0.0
                s1 = 0.0
                s2 = 0.0
                for m in range(3):
                    gm0, gm1, gm2 = g[2 + m, 0], g[2 + m, 1], g[2 + m, 2]
                    ng = n0 * gm0 + n1 * gm1 + n2 * gm2
                    t = Tm[e, q, j, m] / L
                    s0 += t * (gm0 - ng * n0)
                    s1 += t * (gm1 - ng * n1)
                    s2 += t * (gm2 - ng * n2)
                # sigma x r2 and r1 x sigma
                u[3 + j, 0, 0] = s1 * r22 - s2 * r21
                u[3 + j, 0, 1] = s2 * r20 - s0 * r22
                u[3 + j, 0, 2] = s0 * r21 - s1 * r20
                u[3 + j, 1, 0] = r11 * s2 - r12 * s1
                u[3 + j, 1, 1] = r12 * s0 - r10 * s2
                u[3 + j, 1, 2] = r10 * s1 - r11 * s0
                u[3 + j, 2, 0] = n0
                u[3 + j, 2, 1] = n1
                u[3 + j, 2, 2] = n2
                t0, t1, t2 = Tm[e, q, j, 0], Tm[e, q, j, 1], Tm[e, q, j, 2]
                bj = beta[3 + j]
                for k in range(n12):
                    bj[k] = -(t0 * s2q[k] + t1 * s3q[k] + t2 * s4q[k])
            # da rows: A1 = -[r2]x (times S_u), A2 = [r1]x (times S_v); row 6 + c', column c
            u[6, 0, 0] = 0.0
            u[6, 0, 1] = r22
            u[6, 0, 2] = -r21
            u[7, 0, 0] = -r22
            u[7, 0, 1] = 0.0
            u[7, 0, 2] = r20
            u[8, 0, 0] = r21
            u[8, 0, 1] = -r20
            u[8, 0, 2] = 0.0
            u[6, 1, 0] = 0.0
            u[6, 1, 1] = -r12
            u[6, 1, 2] = r11
            u[7, 1, 0] = r12
            u[7, 1, 1] = 0.0
            u[7, 1, 2] = -r10
            u[8, 1, 0] = -r11
            u[8, 1, 1] = r10
            u[8, 1, 2] = 0.0
            sw = np.sqrt(w)
            for r in range(3, 9):
                brow = Bst[r * nq + q]
                br = beta[r]
                for c in range(3):
                    x0, x1, x2 = sw * u[r, 0, c], sw * u[r, 1, c], sw * u[r, 2, c]
                    o = brow[12 * c:12 * c + 12]
                    for k in range(n12):
                        o[k] = x0 * s0q[k] + x1 * s1q[k] + x2 * br[k]
            # ---- scalar parts: membrane geometric (x I3) and the [rho]x coupling of r_u, r_v
            S01[q, :] = s0q
            S01[nq + q, :] = s1q
            w0, w1, w2 = w * 2 * np0, w * 2 * np1, w * np2
            o0 = W01[q]
            o1 = W01[nq + q]
            for k in range(n12):
                o0[k] = w0 * s0q[k] + w2 * s1q[k]
                o1[k] = w1 * s1q[k] + w2 * s0q[k]
            for k in range(n12):
                mu[k] = mp0 * s2q[k] + mp1 * s3q[k] + mp2 * s4q[k]
            xq = Xc[q]
            rh = (rh0, rh1, rh2)
            for m in range(3):
                wr = w * rh[m]
                o = xq[12 * m:12 * m + 12]
                for k in range(n12):
                    o[k] = wr * s1q[k]
            # ---- da rows of D B: H / L^2 on da, H = -(c n^T + n c^T) - nc I + 3 nc n n^T, plus
            # 2 (Pn / L) mu (x) e_a: the coupling of da with the curvature rows (the factor 2 and
            # the final symmetrization give the term and its transpose)
            nv = (n0, n1, n2)
            cv = (cv0, cv1, cv2)
            iL2 = 1.0 / (L * L)
            for i in range(3):
                drow = DBst[(6 + i) * nq + q]
                for j in range(3):
                    h = -(cv[i] * nv[j] + nv[i] * cv[j]) + 3 * nc * nv[i] * nv[j]
                    if i == j:
                        h -= nc
                    h *= iL2
                    srow = Bst[(6 + j) * nq + q]
                    if j == 0:
                        for m in range(n36):
                            drow[m] = h * srow[m]
                    else:
                        for m in range(n36):
                            drow[m] += h * srow[m]
                for a in range(3):
                    pn = -nv[i] * nv[a]
                    if a == i:
                        pn += 1.0
                    pn *= 2.0 * sw / L
                    o = drow[12 * a:12 * a + 12]
                    for k in range(n12):
                        o[k] += pn * mu[k]
        _dots3(ST[e], FGT, fe)
        for k in range(12):
            for c in range(3):
                fe_out[e, 3 * k + c] += fe[k, c]
        if not tangent:
            continue

        # ---- membrane strain rows: project the raw rows over the points, then Tm and sqrt(w)
        for i in range(3):
            BXr[i] = np.dot(P[e], BXr[i])
        for q in range(nq):
            sw = np.sqrt(wdA[e, q])
            for i in range(3):
                t0, t1, t2 = 0.5 * sw * Tm[e, q, i, 0], 0.5 * sw * Tm[e, q, i, 1], 0.5 * sw * Tm[e, q, i, 2]
                brow = Bst[i * nq + q]
                x0, x1, x2 = BXr[0, q], BXr[1, q], BXr[2, q]
                for m in range(n36):
                    brow[m] = t0 * x0[m] + t1 * x1[m] + t2 * x2[m]
        # ---- material rows of D B: ABD B_q for all points in one product
        for i in range(6):
            for j in range(6):
                Dm[i, j] = abd[e, i, j]
        DBst[:6 * nq].reshape((6, nq * 36))[:, :] = np.dot(Dm, Bst[:6 * nq].reshape((6, nq * 36)))
        # ---- K = B^T D B (+ geometric) in component-major local dofs (BLAS products). Terms
        # X + X^T are added as 2 X: the final symmetrization 0.5 (K + K^T) restores them.
        K[:, :] = np.dot(Bst.T, DBst)
        M[:, :] = np.dot(S01.T, W01)                       # membrane geometric, times I3
        for a in range(3):
            for k in range(12):
                o = K[12 * a + k, 12 * a:12 * a + 12]
                mk = M[k]
                for l in range(n12):
                    o[l] += mk[l]
        # [rho]x coupling: K[(a, k), (b, l)] += eps_abm V_m[k, l], V_m = W_m - W_m^T;
        # for cyclic (a, b, m), W_m goes to block (a, b) and -W_m^T's transpose to (b, a)
        Wm[:, :] = np.dot(S01[:nq].T, Xc)
        for a in range(3):
            b = (a + 1) % 3
            m = (a + 2) % 3
            for k in range(12):
                wk = Wm[k, 12 * m:12 * m + 12]
                oab = K[12 * a + k, 12 * b:12 * b + 12]
                oba = K[12 * b + k, 12 * a:12 * a + 12]
                for l in range(n12):
                    oab[l] += 2.0 * wk[l]
                    oba[l] -= 2.0 * wk[l]
        for i in range(36):                                # exact symmetry
            for j in range(i):
                sym = 0.5 * (K[i, j] + K[j, i])
                K[i, j] = sym
                K[j, i] = sym
        # scatter in edofs order (3 k + c): the three components of a block are adjacent in CSR
        for i in range(36):
            ki = 12 * (i % 3) + i // 3
            for j in range(36):
                data[scatter[e, 36 * i + j]] += K[ki, 12 * (j % 3) + j // 3]


@njit(cache=True, fastmath=False, nogil=True, error_model="numpy")
def strain_energy_kernel(qc, ecoef, S, wdA, Tm, Aref, Bref, P, abd):  # pragma: no cover - compiled
    """Strain energy ``U = 1/2 sum_e sum_q wdA (e . ABD e)`` [J], ``e = (eps, kappa)`` the
    assumed membrane strains and curvatures of
    :func:`petalsim.elements.shell_numpy.strains` (same algebra, one element at a
    time: the output path evaluates it at every frame); the sum of
    :func:`element_energy_kernel`'s."""
    out = np.empty(wdA.shape[0])
    element_energy_kernel(qc, ecoef, S, wdA, Tm, Aref, Bref, P, abd, out)
    return out.sum()


@njit(cache=True, fastmath=False, nogil=True, error_model="numpy")
def element_energy_kernel(qc, ecoef, S, wdA, Tm, Aref, Bref, P, abd, out):  # pragma: no cover - compiled
    """Each element's strain energy [J] into ``out (n_el,)`` (see :func:`strain_energy_kernel`):
    the stacked shells of a model in one call per thread."""
    n_el, nq = wdA.shape
    Xr = np.empty((nq, 3))
    bq = np.empty((nq, 3))
    e6 = np.empty(6)
    xe = np.empty((12, 3))
    G = np.empty((nq * 5, 3))
    Xb = np.empty((nq, 3))
    for e in range(n_el):
        U = 0.0
        for k in range(12):                 # the element's coefficients, gathered once
            for c in range(3):
                xe[k, c] = qc[ecoef[e, k], c]
        _rows3(S[e].reshape((nq * 5, 12)), xe, G)        # r_u, r_v, r_uu, r_vv, r_uv per point
        for q in range(nq):
            g = G[5 * q:5 * q + 5]
            L, n0, n1, n2 = _metric_point(g, Aref, e, q, Xr)
            for m in range(3):
                bq[q, m] = (g[2 + m, 0] * n0 + g[2 + m, 1] * n1 + g[2 + m, 2] * n2) - Bref[e, q, m]
        _rows3(P[e], Xr, Xb)                             # assumed membrane metric change
        for q in range(nq):
            for i in range(3):
                t0, t1, t2 = Tm[e, q, i, 0], Tm[e, q, i, 1], Tm[e, q, i, 2]
                e6[i] = 0.5 * (t0 * Xb[q, 0] + t1 * Xb[q, 1] + t2 * Xb[q, 2])
                e6[3 + i] = -(t0 * bq[q, 0] + t1 * bq[q, 1] + t2 * bq[q, 2])
            w = 0.0
            for i in range(6):
                s = 0.0
                for j in range(6):
                    s += abd[e, i, j] * e6[j]
                w += e6[i] * s
            U += 0.5 * wdA[e, q] * w
        out[e] = U


@njit(cache=True, fastmath=False, nogil=True, error_model="numpy")
def states_energy_kernel(QC, ecoef, S, wdA, Tm, Aref, Bref, P, abd, out):  # pragma: no cover - compiled
    """:func:`element_energy_kernel` of several states: ``QC (n_states, n_coef, 3)`` -> ``out
    (n_states, n_el)`` (a batch of output states in one call per thread)."""
    for k in range(QC.shape[0]):
        element_energy_kernel(QC[k], ecoef, S, wdA, Tm, Aref, Bref, P, abd, out[k])
