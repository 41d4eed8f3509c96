"""Incomplete-cubic (Adini-Clough-Melosh type) interpolation of the 4-node ANCF thin shell.

Each corner node carries a value and its two derivatives; the 12 functions of an element span
the monomials ``1, s, t, s^2, st, t^2, s^3, s^2 t, s t^2, t^3, s^3 t, s t^3`` (Dufva & Shabana
2005; Schwab, Gerstmayr & Meijaard 2007). Function ``3*i + k`` belongs to node ``i`` and kind
``k`` (0: value, 1: d/du, 2: d/dv of the material chart ``(u, v)``).

Where the monomials live decides what the element can represent. On the parent square
(:func:`shape`, the classical choice) the nodal chart gradients must be mapped by the bilinear
Jacobian, and on a trapezoid or a kite a quadratic field of the chart, ``u^2`` say, is not in the
span (it contains ``xi^2 eta^2``): exact nodal data of a constant-curvature state give the wrong
curvature, and the element fails the patch test (strain energy 9% high on a 2 x 2 trapezoid
chart) and converges slowly. :class:`AffineBasis` puts the monomials in each element's *affine
chart coordinates* ``(s, t) = J_0^{-1} (x - x_c)`` (``x_c`` the centre and ``J_0`` the chart
Jacobian of the element at its centre), a non-parametric element in the sense of Irons & Razzaque
(1972): the span then holds every cubic of the chart, so constant-strain and constant-curvature
states are reproduced exactly on any convex quadrilateral (tested to round-off), and on a
parallelogram the functions are those of the parent square exactly. The price is that on an edge
that is not parallel to an affine axis the trace of ``s^3 t`` is quartic: the displacement is
not continuous there to O(h^4) (a non-conforming element that passes the patch test, which is what
convergence needs; Irons & Razzaque 1972, Strang & Fix 1973 sec. 4.2).

Array conventions: parent points ``xi (n_qp, 2)``; per-element rows ``(n_el, n_qp, n_rows, 12)``.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

CORNERS = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
_EXP = np.array([[0, 0], [1, 0], [0, 1], [2, 0], [1, 1], [0, 2],
                 [3, 0], [2, 1], [1, 2], [0, 3], [3, 1], [1, 3]])
#: derivative orders of the rows an element evaluates: value, d/du, d/dv, d2/du2, d2/dv2, d2/dudv
ROWS = ((0, 0), (1, 0), (0, 1), (2, 0), (0, 2), (1, 1))


def monomials(p: np.ndarray, dx: int = 0, dy: int = 0) -> np.ndarray:
    """Derivative ``(dx, dy)`` of the 12 monomials at points ``p (..., 2)``: shape (..., 12)."""
    p = np.asarray(p, dtype=float)
    x, y = p[..., 0:1], p[..., 1:2]
    px, py = _EXP[:, 0], _EXP[:, 1]
    cx = np.ones(12)
    cy = np.ones(12)
    ex, ey = px.copy(), py.copy()
    for _ in range(dx):
        cx = cx * ex
        ex = ex - 1
    for _ in range(dy):
        cy = cy * ey
        ey = ey - 1
    # powers 0..3 by products and a gather (a float power over the (n_el, n, 12) arrays cost
    # 0.2 s of a telescope's set-up)
    xp = np.concatenate([np.ones_like(x), x, x * x, x * x * x], axis=-1)
    yp = np.concatenate([np.ones_like(y), y, y * y, y * y * y], axis=-1)
    xe = np.where(ex >= 0, xp[..., np.maximum(ex, 0)], 0.0)
    ye = np.where(ey >= 0, yp[..., np.maximum(ey, 0)], 0.0)
    return cx * cy * xe * ye


@lru_cache(maxsize=1)
def _parent_coefficients() -> np.ndarray:
    rows = []
    for c in CORNERS:
        rows += [monomials(c), monomials(c, 1, 0), monomials(c, 0, 1)]
    return np.linalg.inv(np.array(rows))


def shape(xi: np.ndarray, dx: int = 0, dy: int = 0) -> np.ndarray:
    """Parent-square shape functions (or their ``(dx, dy)`` derivative) at ``xi (n_qp, 2)``:
    ``(n_qp, 12)``; the nodal functionals are the parent derivatives d/dxi, d/deta."""
    return monomials(np.atleast_2d(np.asarray(xi, dtype=float)), dx, dy) @ _parent_coefficients()


def bilinear(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear functions ``(n_qp, 4)`` and their parent derivatives ``(n_qp, 4, 2)``."""
    xi = np.atleast_2d(xi)
    x, y = xi[:, 0:1], xi[:, 1:2]
    cx, cy = CORNERS[:, 0], CORNERS[:, 1]
    N = 0.25 * (1 + cx * x) * (1 + cy * y)
    dN = np.stack([0.25 * cx * (1 + cy * y), 0.25 * cy * (1 + cx * x)], axis=-1)
    return N, dN


class AffineBasis:
    """The 12 shape functions of every element in its affine chart coordinates.

    Parameters
    ----------
    corners
        Chart coordinates of the element corners ``(n_el, 4, 2)``, counter-clockwise.

    Attributes
    ----------
    center, J0, J0inv
        ``x_c (n_el, 2)``, ``J_0 (n_el, 2, 2)`` (``dx_a / dxi_b`` at the centre) and its inverse.
    coefficients
        ``C (n_el, 12, 12)``: shape function ``j = sum_m monomial_m(s, t) C[m, j]``, from the
        inverse of the nodal functionals (value, d/du, d/dv at the corners) on the monomials.
    conditioning
        2-norm condition number of each element's functional matrix (distortion indicator).
    """

    def __init__(self, corners: np.ndarray):
        X = np.asarray(corners, dtype=float)
        self.corners = X
        _, dN0 = bilinear(np.zeros((1, 2)))
        self.center = X.mean(axis=1)
        self.J0 = np.einsum("nb,ena->eab", dN0[0], X)
        self.J0inv = np.linalg.inv(self.J0)
        sc = self.local(X)                                                  # (n_el, 4, 2)
        Ji = self.J0inv
        V = np.empty((X.shape[0], 12, 12))
        for i in range(4):
            m1, m2 = monomials(sc[:, i], 1, 0), monomials(sc[:, i], 0, 1)
            V[:, 3 * i] = monomials(sc[:, i])
            V[:, 3 * i + 1] = m1 * Ji[:, 0, 0, None] + m2 * Ji[:, 1, 0, None]
            V[:, 3 * i + 2] = m1 * Ji[:, 0, 1, None] + m2 * Ji[:, 1, 1, None]
        self.conditioning = np.linalg.cond(V)
        self.coefficients = np.linalg.inv(V)

    def local(self, x: np.ndarray) -> np.ndarray:
        """Affine coordinates ``(n_el, n, 2)`` of chart points ``x (n_el, n, 2)``."""
        return np.einsum("eab,enb->ena", self.J0inv, x - self.center[:, None, :])

    def chart_points(self, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Chart points ``(n_el, n_qp, 2)`` of parent points ``xi (n_qp, 2)`` (bilinear map) and
        the determinant of its Jacobian ``(n_el, n_qp)``."""
        N, dN = bilinear(xi)
        x = np.einsum("qn,ena->eqa", N, self.corners)
        J = np.einsum("qnb,ena->eqab", dN, self.corners)
        return x, np.linalg.det(J)

    def rows(self, xi: np.ndarray, orders=ROWS) -> np.ndarray:
        """Shape rows ``(n_el, n_qp, len(orders), 12)`` at parent points ``xi (n_qp, 2)``: the
        chart derivatives of the given orders ``(d/du count, d/dv count)`` (up to second)."""
        x, _ = self.chart_points(np.atleast_2d(xi))
        return self.rows_at(self.local(x), orders)

    def rows_at(self, s: np.ndarray, orders=ROWS) -> np.ndarray:
        """Shape rows ``(n_el, n, len(orders), 12)`` at affine points ``s (n_el, n, 2)``."""
        Ji = self.J0inv[:, None]                        # ds_b/dx_a = Ji[b, a]
        M = {o: monomials(s, *o) for o in ((0, 0), (1, 0), (0, 1), (2, 0), (0, 2), (1, 1))}
        out = []
        for du, dv in orders:
            a = [0] * du + [1] * dv                     # chart directions differentiated
            if len(a) == 0:
                m = M[(0, 0)]
            elif len(a) == 1:
                m = M[(1, 0)] * Ji[..., 0, a[0], None] + M[(0, 1)] * Ji[..., 1, a[0], None]
            elif len(a) == 2:
                p, q = a
                m = (M[(2, 0)] * (Ji[..., 0, p] * Ji[..., 0, q])[..., None]
                     + M[(0, 2)] * (Ji[..., 1, p] * Ji[..., 1, q])[..., None]
                     + M[(1, 1)] * (Ji[..., 0, p] * Ji[..., 1, q] + Ji[..., 1, p] * Ji[..., 0, q])[..., None])
            else:
                raise ValueError("rows: derivatives up to second order only")
            out.append(np.einsum("enm,emj->enj", m, self.coefficients))
        return np.stack(out, axis=2)
