"""Strain recovery of the ANCF shell: membrane strains and curvatures of every element at a
parent point, for stresses and ply failure indices (:meth:`petalsim.shell_model.ShellModel.ply_strains`
and friends)."""
from __future__ import annotations

import numpy as np

from . import acm
from .membrane import linear_fit
from .quadrature import square_rule
from .shell_reference import metric, reference_geometry


def strains_at(shell, q: np.ndarray, xi=(0.0, 0.0)):
    """Membrane strains ``eps (n_el, 3)`` and curvatures ``kappa (n_el, 3)`` (local Voigt,
    laminate frame) of every element of ``shell`` at the parent point ``xi``.

    The assumed membrane strain is a field over the element: its linear part is evaluated at
    ``xi`` from the fit at the quadrature points, plus ``gamma`` times the compatible strain
    there."""
    xi = np.atleast_2d(np.asarray(xi, dtype=float))[:1]
    x, _ = shell.basis.chart_points(xi)
    sx = shell.basis.local(x)                                            # (n_el, 1, 2)
    rows = shell.basis.rows_at(sx, acm.ROWS[1:])
    c = np.asarray(q, dtype=float).reshape(-1, 3)[shell.ecoef]
    g = np.einsum("eqdk,ekc->eqdc", rows, c)
    r1, r2 = g[..., 0, :], g[..., 1, :]
    a = np.cross(r1, r2)
    n = a / np.linalg.norm(a, axis=-1, keepdims=True)
    ref = reference_geometry(rows, shell.q_ref.reshape(-1, 3)[shell.ecoef],
                             lambda R1: shell.reference_direction(x, R1), shell.curvature)
    X = metric(r1, r2) - ref.A
    if shell.membrane == "assumed":
        gq = shell.kinematics(q)
        Xq = metric(gq[..., 0, :], gq[..., 1, :]) - shell.A
        xq, _ = shell.basis.chart_points(square_rule(shell.quadrature)[0])
        lin = linear_fit(shell.basis.local(xq), shell.wdA, Xq, sx)
        X = (1 - shell.stabilization) * lin + shell.stabilization * X
    b = np.einsum("...kc,...c->...k", g[..., 2:, :], n) - ref.B
    eps = 0.5 * np.einsum("...ij,...j->...i", ref.Tm, X)
    kap = -np.einsum("...ij,...j->...i", ref.Tm, b)
    return eps[:, 0], kap[:, 0]
