"""Quadrature over a mesh's chart (independent of any element), for exact reference integrals."""
from __future__ import annotations

import numpy as np

from ..elements.acm import bilinear
from ..elements.quadrature import square_rule


def chart_rule(mesh, n: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Points ``(n_el * n^2, 2)`` and weights (chart measure) of n x n Gauss points over each
    element's bilinear chart map: exact for polynomial integrands of the chart up to the rule's
    degree (the elements' straight-sided charts tile the domain exactly)."""
    xi, w = square_rule(int(n))
    N, dN = bilinear(xi)
    X = mesh.chart[mesh.quads]
    x = np.einsum("qn,ena->eqa", N, X)
    det = np.linalg.det(np.einsum("qnb,ena->eqab", dN, X))
    return x.reshape(-1, 2), (w[None, :] * det).ravel()
