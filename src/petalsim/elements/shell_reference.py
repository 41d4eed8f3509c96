"""Reference kinematics of the ANCF thin shell: the reference surface's metric, curvature and
local laminate frames at given points of every element, written once for the quadrature points
(:class:`~petalsim.elements.kirchhoff.KirchhoffShell`) and for strain recovery
(:mod:`petalsim.elements.shell_recovery`).

At each point: ``R_a`` the chart gradients of the reference, ``N = R_u x R_v / |R_u x R_v|``,
``e1`` the laminate's 0-degree direction projected on the tangent plane (normalized), ``e2 = N x
e1``, and ``c = d(u, v)/d(s1, s2)`` the least-squares map from the orthonormal ``(e1, e2)``
coordinates to the chart ones (``c^T A c = I``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

#: an in-plane reference direction shorter than this (unit input) is normal to the shell
_MIN_IN_PLANE = 1e-8


def dot(a, b):
    """``a . b`` over the last axis."""
    return np.sum(a * b, axis=-1)


def tensor_to_voigt(c: np.ndarray) -> np.ndarray:
    """``Tm (..., 3, 3)``: chart tensor ``[X11, X22, X12]`` -> local Voigt ``[Y11, Y22, 2 Y12]``
    of ``Y = c^T X c``."""
    c11, c12, c21, c22 = c[..., 0, 0], c[..., 0, 1], c[..., 1, 0], c[..., 1, 1]
    return np.stack([
        np.stack([c11 * c11, c21 * c21, 2 * c11 * c21], -1),
        np.stack([c12 * c12, c22 * c22, 2 * c12 * c22], -1),
        np.stack([2 * c11 * c12, 2 * c21 * c22, 2 * (c11 * c22 + c21 * c12)], -1)], -2)


def metric(r1: np.ndarray, r2: np.ndarray) -> np.ndarray:
    """Covariant metric ``[a11, a22, a12] (..., 3)`` of the chart gradients ``r1, r2 (..., 3)``."""
    return np.stack([dot(r1, r1), dot(r2, r2), dot(r1, r2)], -1)


@dataclass(frozen=True)
class ReferenceGeometry:
    """The reference surface at points ``(n_el, n, ...)``: gradients ``g (.., 5, 3)`` (r_u, r_v,
    r_uu, r_vv, r_uv), area stretch ``L = |R_u x R_v|``, metric ``A`` and curvature ``B``
    (``[11, 22, 12]``; zero with ``curvature="ignored"``), ``Tm`` (:func:`tensor_to_voigt` of
    ``c``) and the frames ``(e1, e2, N)`` as columns ``(.., 3, 3)``."""

    g: np.ndarray
    L: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Tm: np.ndarray
    frames: np.ndarray


def reference_geometry(rows: np.ndarray, coefficients: np.ndarray, direction_of,
                       curvature: str) -> ReferenceGeometry:
    """The reference geometry from the derivative rows ``rows (n_el, n, 5, 12)`` of the points
    and the elements' reference coefficient vectors ``(n_el, 12, 3)``; ``direction_of(R_u)``
    gives the laminate's 0-degree directions ``(n_el, n, 3)`` there. InputError where a direction
    is normal to the shell."""
    g = np.einsum("eqdk,ekc->eqdc", rows, coefficients)
    R1, R2 = g[..., 0, :], g[..., 1, :]
    a = np.cross(R1, R2)
    L = np.linalg.norm(a, axis=-1)
    N = a / L[..., None]
    d = direction_of(R1)
    e1 = d - dot(d, N)[..., None] * N
    nrm = np.linalg.norm(e1, axis=-1)
    if np.any(nrm < _MIN_IN_PLANE):
        raise InputError("mesh.directions: the laminate reference direction is normal to the shell")
    e1 /= nrm[..., None]
    e2 = np.cross(N, e1)
    G = np.stack([R1, R2], axis=-1)                                        # (..., 3, 2)
    E = np.stack([e1, e2], axis=-1)
    c = np.linalg.solve(G.swapaxes(-1, -2) @ G, G.swapaxes(-1, -2) @ E)   # (..., 2, 2)
    if curvature == "exact":
        B = np.stack([dot(g[..., k, :], N) for k in (2, 3, 4)], -1)
    else:
        B = np.zeros(R1.shape[:-1] + (3,))
    return ReferenceGeometry(g, L, metric(R1, R2), B, tensor_to_voigt(c), np.stack([e1, e2, N], axis=-1))
