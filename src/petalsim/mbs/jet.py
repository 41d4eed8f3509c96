"""Second-order forward derivatives of small vector functions (joint kinematics).

A :class:`Jet` carries the value ``val (k,)`` of a k-vector function of a joint's local
coordinates ``x (n,)``, its Jacobian ``jac (k, n)`` and, when requested, the per-component
Hessians ``hess (k, n, n)`` (``None`` = zero). The primitives (points and directions on bodies,
see :mod:`petalsim.mbs.kinematics`) are at most quadratic polynomials of the coordinates whose
derivatives are written in closed form; the operations below (sums, dot and cross products,
products, ``sqrt``, ``atan2``) apply the exact chain rule. Joint equations, hinge angles and
their gradients and Hessians therefore need no finite differences.

Sizes are those of one joint (``n`` up to a few tens), so dense arrays are used.
"""
from __future__ import annotations

import numpy as np

from .rotation import EPS3


class Jet:
    """Value, Jacobian and optional Hessian of a k-vector function of n local coordinates."""

    __slots__ = ("val", "jac", "hess", "second")

    def __init__(self, val, jac, hess=None, second: bool = False):
        self.val = val          # float arrays, not copied
        self.jac = jac
        self.hess = hess
        self.second = second

    # ------------------------------------------------------------------ constructors
    @staticmethod
    def constant(val, n: int, second: bool = False) -> "Jet":
        val = np.atleast_1d(np.asarray(val, dtype=float))
        return Jet(val, _zeros(val.size, n), None, second)

    @property
    def k(self) -> int:
        return self.val.shape[0]

    @property
    def n(self) -> int:
        return self.jac.shape[1]

    def copy_val(self) -> "Jet":
        """A jet with its own copy of ``val`` (derivatives shared)."""
        return Jet(self.val.copy(), self.jac, self.hess, self.second)

    def hess_or_zero(self) -> np.ndarray:
        if self.hess is None:
            return np.zeros((self.k, self.n, self.n))
        return self.hess

    # ------------------------------------------------------------------ linear operations
    def __add__(self, other: "Jet") -> "Jet":
        return Jet(self.val + other.val, self.jac + other.jac, _hadd(self.hess, other.hess),
                   self.second or other.second)

    def __sub__(self, other: "Jet") -> "Jet":
        return Jet(self.val - other.val, self.jac - other.jac,
                   _hadd(self.hess, None if other.hess is None else -other.hess),
                   self.second or other.second)

    def __neg__(self) -> "Jet":
        return Jet(-self.val, -self.jac, None if self.hess is None else -self.hess, self.second)

    def scaled(self, c) -> "Jet":
        """Multiply by a constant scalar or per-component constants ``c (k,)``."""
        c = np.asarray(c, dtype=float)
        cv = c if c.ndim == 0 else c[:, None]
        h = None if self.hess is None else self.hess * (c if c.ndim == 0 else c[:, None, None])
        return Jet(self.val * c, self.jac * cv, h, self.second)

    def __getitem__(self, idx) -> "Jet":
        idx = np.atleast_1d(np.arange(self.k)[idx])
        return Jet(self.val[idx], self.jac[idx], None if self.hess is None else self.hess[idx],
                   self.second)


_ZEROS = {}


def _zeros(k, n):
    z = _ZEROS.get((k, n))
    if z is None:
        z = _ZEROS[(k, n)] = np.zeros((k, n))
        z.flags.writeable = False
    return z


def _skew(v):
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _cross3(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _hadd(a, b):
    if a is None:
        return b
    if b is None:
        return a
    return a + b


def concat(jets) -> Jet:
    """Stack the components of several jets (same n)."""
    second = any(j.second for j in jets)
    if second and any(j.hess is not None for j in jets):
        h = np.concatenate([j.hess_or_zero() for j in jets])
    else:
        h = None
    return Jet(np.concatenate([j.val for j in jets]), np.vstack([j.jac for j in jets]), h, second)


def dot(a: Jet, b: Jet) -> Jet:
    """Scalar product of two 3-vectors (k = 1)."""
    second = a.second or b.second
    val = np.array([a.val[0] * b.val[0] + a.val[1] * b.val[1] + a.val[2] * b.val[2]])
    jac = (a.val @ b.jac + b.val @ a.jac)[None, :]
    h = None
    if second:
        t = a.jac.T @ b.jac
        h = t + t.T
        if b.hess is not None:
            h = h + np.einsum("i,inm->nm", a.val, b.hess)
        if a.hess is not None:
            h = h + np.einsum("i,inm->nm", b.val, a.hess)
        h = h[None]
    return Jet(val, jac, h, second)


def cross(a: Jet, b: Jet) -> Jet:
    """Cross product of two 3-vectors."""
    second = a.second or b.second
    val = _cross3(a.val, b.val)
    jac = _skew(a.val) @ b.jac - _skew(b.val) @ a.jac
    h = None
    if second:
        t = np.einsum("ijk,jn,km->inm", EPS3, a.jac, b.jac)
        h = t + t.transpose(0, 2, 1)
        if b.hess is not None:
            h = h + np.einsum("ik,knm->inm", _skew(a.val), b.hess)
        if a.hess is not None:
            h = h - np.einsum("ij,jnm->inm", _skew(b.val), a.hess)
        # (a x b)_i = eps_ijk a_j b_k: a_j H(b_k) terms = [a]x H(b); b_k H(a_j) terms = -[b]x H(a)
    return Jet(val, jac, h, second)


def mul(s: Jet, b: Jet) -> Jet:
    """Product of a scalar jet ``s`` (k = 1) with a jet ``b`` (any k)."""
    second = s.second or b.second
    s0, sJ = s.val[0], s.jac[0]
    val = s0 * b.val
    jac = s0 * b.jac + np.outer(b.val, sJ)
    h = None
    if second:
        t = np.einsum("n,im->inm", sJ, b.jac)
        h = t + t.transpose(0, 2, 1)
        if b.hess is not None:
            h = h + s0 * b.hess
        if s.hess is not None:
            h = h + b.val[:, None, None] * s.hess[0][None]
    return Jet(val, jac, h, second)


def sqrt(a: Jet) -> Jet:
    """Square root of a positive scalar jet."""
    r = np.sqrt(a.val[0])
    g = a.jac[0] / (2.0 * r)
    h = None
    if a.second:
        h = -np.outer(a.jac[0], a.jac[0]) / (4.0 * r ** 3)
        if a.hess is not None:
            h = h + a.hess[0] / (2.0 * r)
        h = h[None]
    return Jet(np.array([r]), g[None, :], h, a.second)


def atan2(y: Jet, x: Jet) -> Jet:
    """``atan2(y, x)`` of two scalar jets (value in (-pi, pi])."""
    second = y.second or x.second
    Y, X = y.val[0], x.val[0]
    rho = X * X + Y * Y
    tY, tX = X / rho, -Y / rho
    gY, gX = y.jac[0], x.jac[0]
    g = tY * gY + tX * gX
    h = None
    if second:
        tYY, tXX, tXY = -2 * X * Y / rho ** 2, 2 * X * Y / rho ** 2, (Y * Y - X * X) / rho ** 2
        c = np.outer(gY, gX)
        h = tYY * np.outer(gY, gY) + tXX * np.outer(gX, gX) + tXY * (c + c.T)
        if y.hess is not None:
            h = h + tY * y.hess[0]
        if x.hess is not None:
            h = h + tX * x.hess[0]
        h = h[None]
    return Jet(np.array([np.arctan2(Y, X)]), g[None, :], h, second)
