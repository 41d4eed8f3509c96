"""Surface integrals of the ANCF shell's reference surface: quadrature rules, the constant mass
matrix and the consistent forces of dead loads (line loads on element edges, surface tractions).

Each function takes a :class:`~petalsim.elements.kirchhoff.KirchhoffShell` (its basis, mesh,
reference coordinates and element coefficient vectors).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import InputError
from . import acm
from .quadrature import gauss_1d, square_rule

# parent edges of the quad: (local node a, local node b, fixed parent coordinate index, value)
_EDGES = ((0, 1, 1, -1.0), (1, 2, 0, 1.0), (2, 3, 1, 1.0), (3, 0, 0, -1.0))
#: Gauss points per direction of the mass and load integrals (exact for the cubic rows' products)
_LOAD_POINTS = 6


@dataclass(frozen=True)
class SurfaceRule:
    """Quadrature points of the reference surface, for area integrals over the shell.

    ``shape (n_el, n_qp, 12)`` value rows, ``weights (n_el, n_qp)`` [m^2] (weight times
    reference area element), ``points``/``normals (n_el, n_qp, 3)`` of the reference [m], and
    ``chart (n_el, n_qp, 2)``. ``positions(q)`` gives the current points ``(n_el * n_qp, 3)``."""

    shape: np.ndarray
    weights: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    chart: np.ndarray
    ecoef: np.ndarray

    def positions(self, q: np.ndarray) -> np.ndarray:
        c = np.asarray(q, dtype=float).reshape(-1, 3)[self.ecoef]
        return np.matmul(self.shape, c).reshape(-1, 3)


def surface_rule(shell, n: int = 4) -> SurfaceRule:
    """n x n Gauss points of every element of ``shell`` on the reference surface."""
    xi, w = square_rule(int(n))
    x, detJ = shell.basis.chart_points(xi)
    rows = shell.basis.rows_at(shell.basis.local(x), acm.ROWS[:3])        # value, d/du, d/dv
    c = shell.q_ref.reshape(-1, 3)[shell.ecoef]
    X, R1, R2 = (np.einsum("eqk,ekc->eqc", rows[:, :, i], c) for i in range(3))
    a = np.cross(R1, R2)
    L = np.linalg.norm(a, axis=-1)
    return SurfaceRule(np.ascontiguousarray(rows[:, :, 0]), w[None, :] * detJ * L, X,
                       a / L[..., None], x, shell.ecoef)


def scalar_mass_matrix(shell, areal_density: np.ndarray) -> sp.csr_matrix:
    """Mass matrix on the coefficient vectors, ``(3 n_nodes, 3 n_nodes)`` [kg, kg m, kg m^2], of
    elements with ``areal_density (n_el,)`` [kg/m^2]."""
    rule = surface_rule(shell, _LOAD_POINTS)
    S = rule.shape
    Me = np.einsum("e,eq,eqk,eql->ekl", areal_density, rule.weights, S, S)
    rows = np.repeat(shell.ecoef, 12, axis=1).ravel()
    cols = np.tile(shell.ecoef, (1, 12)).ravel()
    n = 3 * shell.n_nodes
    return sp.coo_matrix((Me.ravel(), (rows, cols)), shape=(n, n)).tocsr()


def edge_load(shell, nodes, line_force) -> np.ndarray:
    """Consistent generalized force of a dead line load ``line_force (3,)`` [N/m] on the element
    edges whose two end nodes are both in ``nodes`` (reference arc length)."""
    on = np.zeros(shell.n_nodes, dtype=bool)
    on[np.asarray(nodes, dtype=np.int64)] = True
    t = np.asarray(line_force, dtype=float)
    f = np.zeros((3 * shell.n_nodes, 3))
    x1, w1 = gauss_1d(_LOAD_POINTS)
    quads = shell.mesh.quads
    c = shell.q_ref.reshape(-1, 3)[shell.ecoef]
    found = False
    for a, b, fixed, val in _EDGES:
        sel = np.flatnonzero(on[quads[:, a]] & on[quads[:, b]])
        if sel.size == 0:
            continue
        found = True
        xi = np.empty((x1.size, 2))
        xi[:, fixed] = val
        xi[:, 1 - fixed] = x1
        rows = shell.basis.rows(xi, acm.ROWS[:3])[sel]                     # (n_sel, nq, 3, 12)
        _, dN = acm.bilinear(xi)
        # d(chart)/d(edge parameter) along the edge, then dR/ds = R_u u' + R_v v'
        dx = np.einsum("qn,ena->eqa", dN[:, :, 1 - fixed], shell.mesh.chart[quads[sel]])
        Ru = np.einsum("eqk,ekc->eqc", rows[:, :, 1], c[sel])
        Rv = np.einsum("eqk,ekc->eqc", rows[:, :, 2], c[sel])
        ds = np.linalg.norm(Ru * dx[..., 0:1] + Rv * dx[..., 1:2], axis=-1) * w1
        fe = np.einsum("eq,eqk->ek", ds, rows[:, :, 0])
        np.add.at(f, shell.ecoef[sel], fe[..., None] * t)
    if not found:
        raise InputError("edge_load: no element edge has both end nodes in the given node set")
    return f.ravel()


def surface_load(shell, traction) -> np.ndarray:
    """Consistent generalized force of a dead load ``traction (3,)`` [N/m^2] per reference area."""
    rule = surface_rule(shell, _LOAD_POINTS)
    fe = np.einsum("eq,eqk->ek", rule.weights, rule.shape)
    f = np.zeros((3 * shell.n_nodes, 3))
    np.add.at(f, shell.ecoef, fe[..., None] * np.asarray(traction, dtype=float))
    return f.ravel()
