"""Assumed membrane strains of the ANCF thin shell: the cure for membrane locking.

Why. On a curved shell the compatible membrane strain of the cubic interpolation cannot vanish
along an inextensional bending mode unless the mesh is fine: at every quadrature point the
constraint ``eps = 0`` couples the normal displacement (through the curvature) to the tangential
ones, and with 16 points per element there are far more constraints than freedoms. The element
then bends too little (membrane locking: the pinched hemisphere of MacNeal & Harder gives a third
of the right deflection on a 4 x 4 quarter mesh).

What. The membrane strain that enters the energy is

    eps_bar = Pi eps + gamma (eps - Pi eps),

where ``Pi`` is the element-wise L2 projection (reference area measure) of the covariant chart
components ``X_ab = r_a . r_b - R_a . R_b`` onto the linear fields ``1, s, t`` of the element's
affine coordinates: an assumed-strain (B-bar, Hu-Washizu) membrane with a linear strain field per
element (Simo & Hughes 1986, "On the variational foundations of assumed strain methods", J. Appl.
Mech. 53; for Kirchhoff-Love shells Greco, Cuomo & Contrafatto 2017, CMAME 324, project the
membrane strains on a space one degree lower). The linear field reproduces every constant and
linear membrane state exactly (membrane patch test), and relieves locking almost completely.
Alone it leaves in-plane zero-energy modes (nine constraints per element against the in-plane
freedoms of the nodal gradients: a strip of 16 x 1 elements has 57), so a small part ``gamma`` of
the compatible strain is kept, the assumed-strain stabilization of Belytschko, Wong & Stolarski
(1989, "Assumed strain stabilization procedure for the 9-node Lagrange shell element", IJNME 28)
and Belytschko & Bindeman (1993). ``gamma`` scales the stiffness of the would-be mechanisms by
``gamma^2`` and the residual locking energy by the same factor.

The operator is linear and fixed per element, so ``eps_bar`` at the quadrature points is one small
matrix product of the pointwise values: ``X_bar (n_qp, 3) = P X``, ``P = gamma I + (1 - gamma) Pi``;
forces and tangent follow by the chain rule with the adjoint ``W^-1 P^T W`` (``W`` the point
weights), which is ``P`` itself because the projection is self-adjoint in the weighted inner
product: the kernels apply the same matrix to the membrane force weights.
"""
from __future__ import annotations

import numpy as np

#: default share of the compatible membrane strain kept for stability
DEFAULT_STABILIZATION = 0.1


def _linear_rows(s: np.ndarray) -> np.ndarray:
    """The linear fields ``1, s, t`` at affine points ``s (n_el, n, 2)``: ``(n_el, n, 3)``."""
    return np.concatenate([np.ones(s.shape[:-1] + (1,)), s], axis=-1)


def _gram(phi: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Gram matrices ``(n_el, 3, 3)`` of the linear fields ``phi`` in the weighted inner product."""
    return np.einsum("eq,eqa,eqb->eab", weights, phi, phi)


def linear_projection(s: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Element-wise L2 projection onto ``span{1, s, t}`` at the quadrature points.

    Parameters
    ----------
    s
        Affine coordinates of the points ``(n_el, n_qp, 2)``.
    weights
        Quadrature weight times reference area element ``(n_el, n_qp)`` [m^2].

    Returns
    -------
    ``Pi (n_el, n_qp, n_qp)`` with ``(Pi f)_q = sum_r Pi[q, r] f_r`` the projection of the point
    values ``f``; idempotent and self-adjoint in the weighted inner product.
    """
    phi = _linear_rows(s)                                                     # (n_el, nq, 3)
    return np.einsum("eqa,eab,erb,er->eqr", phi, np.linalg.inv(_gram(phi, weights)), phi, weights)


def linear_fit(s: np.ndarray, weights: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The same L2 projection of point ``values (n_el, n_qp, m)`` at the points ``s``, evaluated
    at other affine points ``at (n_el, n, 2)``: ``(n_el, n, m)``."""
    phi = _linear_rows(s)
    coef = np.linalg.solve(_gram(phi, weights), np.einsum("eq,eqa,eqc->eac", weights, phi, values))
    return np.einsum("eqa,eac->eqc", _linear_rows(at), coef)


def assumed_strain_operator(s: np.ndarray, weights: np.ndarray, gamma: float) -> np.ndarray:
    """``P = gamma I + (1 - gamma) Pi`` ``(n_el, n_qp, n_qp)``: ``X_bar = P X`` at the points.

    ``P`` is self-adjoint in the weighted inner product (``W P = P^T W``), so the force weights of
    ``X_bar`` map to those of ``X`` by the same ``P``.
    """
    Pi = linear_projection(s, weights)
    n = Pi.shape[-1]
    return np.ascontiguousarray(gamma * np.eye(n) + (1.0 - gamma) * Pi)
