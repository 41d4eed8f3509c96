"""The NumPy formulation of the ANCF thin shell's element forces and tangents: the specification
the compiled kernel (:mod:`petalsim.elements._kirchhoff_numba`) is tested against, vectorized over
elements and quadrature points (the algebra: :mod:`petalsim.elements.kirchhoff`).

Each function takes a :class:`~petalsim.elements.kirchhoff.KirchhoffShell` (its shape rows,
reference metric and curvature, ``Tm``, assumed-strain operator and ABD at the points).
"""
from __future__ import annotations

import numpy as np

from .shell_reference import dot as _dot, metric

_EYE3 = np.eye(3)


def _skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices ``[v]x`` of ``v (..., 3)``: shape (..., 3, 3)."""
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def strains(shell, g: np.ndarray):
    """Assumed membrane strains, curvatures ``(n_el, nq, 3)`` each, the normal and ``L``."""
    r1, r2 = g[..., 0, :], g[..., 1, :]
    a = np.cross(r1, r2)
    L = np.linalg.norm(a, axis=-1)
    n = a / L[..., None]
    X = metric(r1, r2) - shell.A
    X = np.einsum("eqr,erc->eqc", shell.P, X)
    b = np.einsum("...kc,...c->...k", g[..., 2:, :], n) - shell.B
    eps = 0.5 * np.einsum("...ij,...j->...i", shell.Tm, X)
    kap = -np.einsum("...ij,...j->...i", shell.Tm, b)
    return eps, kap, n, L


def strain_rates(shell, g: np.ndarray, gd: np.ndarray, n: np.ndarray, L: np.ndarray):
    """Rates ``(eps_dot, kappa_dot)`` of the strains at ``g`` moving with ``gd`` (exact, linear
    in ``gd``: zero for any rigid motion)."""
    r1, r2, d1, d2 = g[..., 0, :], g[..., 1, :], gd[..., 0, :], gd[..., 1, :]
    ad = np.cross(d1, r2) + np.cross(r1, d2)
    nd = (ad - n * _dot(n, ad)[..., None]) / L[..., None]
    Xd = np.stack([2 * _dot(r1, d1), 2 * _dot(r2, d2), _dot(r1, d2) + _dot(r2, d1)], -1)
    Xd = np.einsum("eqr,erc->eqc", shell.P, Xd)
    bd = (np.einsum("...kc,...c->...k", gd[..., 2:, :], n)
          + np.einsum("...kc,...c->...k", g[..., 2:, :], nd))
    return (0.5 * np.einsum("...ij,...j->...i", shell.Tm, Xd),
            -np.einsum("...ij,...j->...i", shell.Tm, bd))


def element_forces(shell, q, tangent, v, beta, elastic):
    """Element forces ``(n_el, 36)`` (edofs order) and tangents ``(n_el, 36, 36)`` (NumPy)."""
    S, w, Tm, P = shell.S, shell.wdA, shell.Tm, shell.P
    g = shell.kinematics(q)
    eps, kap, n, L = strains(shell, g)
    sig = np.einsum("eij,eqj->eqi", shell._abd, np.concatenate([eps, kap], -1))
    if not elastic:
        sig = np.zeros_like(sig)
    if v is not None:
        epsd, kapd = strain_rates(shell, g, shell.kinematics(v), n, L)
        sig = sig + beta * np.einsum("eij,eqj->eqi", shell._abd, np.concatenate([epsd, kapd], -1))
    # force weights: of X (membrane, mapped back through the assumed-strain operator) and of b
    n_p = np.einsum("eqr,erc->eqc", P, 0.5 * np.einsum("...ji,...j->...i", Tm, sig[..., :3]))
    m_p = -np.einsum("...ji,...j->...i", Tm, sig[..., 3:])
    r1, r2 = g[..., 0, :], g[..., 1, :]
    cvec = np.einsum("...k,...kc->...c", m_p, g[..., 2:, :])
    Pn = _EYE3 - n[..., :, None] * n[..., None, :]
    rho = np.einsum("...ij,...j->...i", Pn, cvec) / L[..., None]
    fg = np.empty_like(g)
    fg[..., 0, :] = 2 * n_p[..., 0:1] * r1 + n_p[..., 2:3] * r2 + np.cross(r2, rho)
    fg[..., 1, :] = 2 * n_p[..., 1:2] * r2 + n_p[..., 2:3] * r1 + np.cross(rho, r1)
    fg[..., 2:, :] = m_p[..., :, None] * n[..., None, :]
    fg *= w[..., None, None]
    fe = np.einsum("eqdk,eqdc->ekc", S, fg).reshape(-1, 36)
    if not tangent:
        return fe, None

    ne, nq = w.shape
    # material part: strain rows in element dofs (k, c) -> 3 k + c
    dX = np.zeros((ne, nq, 3, 5, 3))
    dX[..., 0, 0, :] = 2 * r1
    dX[..., 1, 1, :] = 2 * r2
    dX[..., 2, 0, :] = r2
    dX[..., 2, 1, :] = r1
    BX = np.einsum("eqidc,eqdk->eqikc", dX, S).reshape(ne, nq, 3, 36)
    BX = np.einsum("eqr,erim->eqim", P, BX)
    rho_k = np.einsum("...ij,...kj->...ki", Pn, g[..., 2:, :]) / L[..., None, None]   # (..., 3, 3)
    db = np.zeros((ne, nq, 3, 5, 3))
    db[..., :, 0, :] = np.cross(r2[..., None, :], rho_k)
    db[..., :, 1, :] = np.cross(rho_k, r1[..., None, :])
    for k in range(3):
        db[..., k, 2 + k, :] = n
    Bb = np.einsum("eqidc,eqdk->eqikc", db, S).reshape(ne, nq, 3, 36)
    Bm = np.concatenate([0.5 * np.einsum("eqij,eqjm->eqim", Tm, BX),
                         -np.einsum("eqij,eqjm->eqim", Tm, Bb)], axis=2)        # (ne, nq, 6, 36)
    Ke = np.einsum("eq,eqim,eij,eqjn->emn", w, Bm, shell._abd, Bm, optimize=True)

    # geometric part at each point in the derivative space (5 x 3) x (5 x 3)
    Kg = np.zeros((ne, nq, 5, 3, 5, 3))
    nc = _dot(n, cvec)[..., None, None]
    nn = n[..., :, None] * n[..., None, :]
    H = (-(cvec[..., :, None] * n[..., None, :]) - (n[..., :, None] * cvec[..., None, :])
         - nc * _EYE3 + 3 * nc * nn) / (L ** 2)[..., None, None]
    A1, A2 = -_skew(r2), _skew(r1)
    A1t, A2t = A1.swapaxes(-1, -2), A2.swapaxes(-1, -2)
    K12 = A1t @ H @ A2 - _skew(rho) + n_p[..., 2, None, None] * _EYE3
    Kg[..., 0, :, 0, :] = A1t @ H @ A1 + 2 * n_p[..., 0, None, None] * _EYE3
    Kg[..., 1, :, 1, :] = A2t @ H @ A2 + 2 * n_p[..., 1, None, None] * _EYE3
    Kg[..., 0, :, 1, :] = K12
    Kg[..., 1, :, 0, :] = K12.swapaxes(-1, -2)
    dn1 = Pn @ A1 / L[..., None, None]
    dn2 = Pn @ A2 / L[..., None, None]
    for k in range(3):
        mk = m_p[..., k, None, None]
        Kg[..., 2 + k, :, 0, :] += mk * dn1
        Kg[..., 0, :, 2 + k, :] += mk * dn1.swapaxes(-1, -2)
        Kg[..., 2 + k, :, 1, :] += mk * dn2
        Kg[..., 1, :, 2 + k, :] += mk * dn2.swapaxes(-1, -2)
    Kg *= w[..., None, None, None, None]
    Kgeo = np.einsum("eqdk,eqdamb,eqml->ekalb", S, Kg, S, optimize=True).reshape(ne, 36, 36)
    K = Ke + Kgeo
    return fe, 0.5 * (K + K.swapaxes(-1, -2))
