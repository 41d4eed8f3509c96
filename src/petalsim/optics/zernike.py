"""Zernike polynomials in Noll's ordering and normalization (Noll 1976, J. Opt. Soc. Am. 66, 207).

On the unit disk, with ``rho`` in [0, 1] and ``theta`` from +x toward +y, term ``j`` (1-based)
of radial order ``n`` and azimuthal frequency ``m >= 0`` is

    Z_j = sqrt(n + 1) R_n^0(rho)                       (m = 0)
    Z_j = sqrt(2 (n + 1)) R_n^m(rho) cos(m theta)      (m != 0, j even)
    Z_j = sqrt(2 (n + 1)) R_n^m(rho) sin(m theta)      (m != 0, j odd)

    R_n^m(rho) = sum_{s=0}^{(n-m)/2} (-1)^s (n - s)! / (s! ((n+m)/2 - s)! ((n-m)/2 - s)!) rho^(n - 2s)

so that the disk average of ``Z_i Z_j`` is ``delta_ij``: a unit coefficient is a unit RMS over the
disk. Within a radial order, ``j`` increases with ``m``. Names follow optical-shop usage
(piston, tip, tilt, defocus, astigmatism, coma, trefoil, spherical, ...).

Why our own basis (40 lines, tested against Noll's Table I) rather than poppy or hcipy: both
pull in astropy and a stack of optics we do not need, for a polynomial that is a few lines.
"""
from __future__ import annotations

from math import factorial

import numpy as np

_FAMILY = {0: "spherical", 1: "coma", 2: "astigmatism", 3: "trefoil", 4: "quadrafoil",
           5: "pentafoil", 6: "hexafoil", 7: "heptafoil", 8: "octafoil", 9: "nonafoil",
           10: "decafoil"}
_RANK = {0: "", 1: "secondary ", 2: "tertiary ", 3: "quaternary ", 4: "quinary "}


def noll_to_nm(j: int) -> tuple[int, int]:
    """Radial order ``n`` and signed azimuthal frequency ``m`` of Noll index ``j >= 1``
    (``m > 0``: cosine term, ``m < 0``: sine term)."""
    if int(j) != j or j < 1:
        raise ValueError(f"Noll index must be a whole number >= 1, got {j!r}")
    j = int(j)
    n = 0
    while (n + 1) * (n + 2) // 2 < j:
        n += 1
    first = n * (n + 1) // 2 + 1                 # first Noll index of radial order n
    ms = [m for m in range(n % 2, n + 1, 2) for _ in range(1 if m == 0 else 2)]
    m = ms[j - first]
    return n, (m if m == 0 or j % 2 == 0 else -m)


def zernike_name(j: int) -> str:
    """Name of Noll term ``j``: "piston", "tip (x)", "tilt (y)", "defocus", then the family
    (spherical, coma, astigmatism, trefoil, quadrafoil, ...) with its rank (secondary, tertiary,
    ...) and "(cos)" / "(sin)" for the azimuthal term, e.g. 5 "astigmatism (sin)", 8 "coma (cos)",
    11 "spherical", 22 "secondary spherical"."""
    n, m = noll_to_nm(j)
    a = abs(m)
    if n == 0:
        return "piston"
    if n == 1:
        return "tip (x)" if m > 0 else "tilt (y)"
    if n == 2 and a == 0:
        return "defocus"
    # the first term of each family: spherical at n = 4, coma at n = 3, the a-foils at n = a
    rank = (n - max(a, {0: 4, 1: 3}.get(a, a))) // 2
    name = _RANK.get(rank, f"rank-{rank + 1} ") + _FAMILY.get(a, f"{a}-foil")
    return name if a == 0 else f"{name} ({'cos' if m > 0 else 'sin'})"


def _radial(n: int, m: int, rho: np.ndarray) -> np.ndarray:
    out = np.zeros_like(rho)
    for s in range((n - m) // 2 + 1):
        c = (-1) ** s * factorial(n - s) / (factorial(s) * factorial((n + m) // 2 - s)
                                           * factorial((n - m) // 2 - s))
        out = out + c * rho ** (n - 2 * s)
    return out


def zernike(j: int, rho, theta) -> np.ndarray:
    """Noll term ``j`` at polar points ``rho`` (unit-disk radius) and ``theta`` [rad]."""
    n, m = noll_to_nm(j)
    rho, theta = np.asarray(rho, float), np.asarray(theta, float)
    R = _radial(n, abs(m), rho)
    if m == 0:
        return np.sqrt(n + 1.0) * R
    trig = np.cos(m * theta) if m > 0 else np.sin(-m * theta)
    return np.sqrt(2.0 * (n + 1)) * R * trig


def zernike_basis(n_terms: int, x, y, radius: float) -> np.ndarray:
    """Terms 1..``n_terms`` at plan points ``(x, y)`` [m] of a disk of ``radius`` [m]:
    ``(len(x), n_terms)``."""
    x, y = np.asarray(x, float) / radius, np.asarray(y, float) / radius
    rho, theta = np.hypot(x, y), np.arctan2(y, x)
    return np.column_stack([zernike(j, rho, theta) for j in range(1, n_terms + 1)])


class ZernikeFit:
    """Area-weighted least-squares fit of Noll terms 1..``n_terms`` on a sampled domain.

    ``x, y (p,)`` [m] are the sample points, ``weights (p,)`` their areas (quadrature weights) and
    ``radius`` the normalizing disk. On a full disk sampled by an exact rule the Gram matrix
    ``G = Z^T W Z / sum W`` is the identity and the fit is the projection; on a segmented,
    gapped or obstructed domain the terms are not orthogonal, the fit is the least-squares
    solution ``c = G^-1 Z^T W d / sum W`` and ``condition`` (``cond(G)``) states how much a
    coefficient can be disturbed by what the basis cannot represent."""

    def __init__(self, x, y, weights, radius: float, n_terms: int = 36):
        self.n_terms = int(n_terms)
        self.radius = float(radius)
        w = np.asarray(weights, float)
        self.weights = w / w.sum()
        self.basis = zernike_basis(self.n_terms, x, y, radius)
        G = self.basis.T @ (self.basis * self.weights[:, None])
        self.gram = G
        self.condition = float(np.linalg.cond(G))
        self._projector = np.linalg.solve(G, (self.basis * self.weights[:, None]).T)   # (n_terms, p)
        self.names = [zernike_name(j) for j in range(1, self.n_terms + 1)]

    def coefficients(self, d) -> np.ndarray:
        """Coefficients ``(n_terms,)`` (the units of ``d``) of the samples ``d (p,)``
        (or ``(p, k)`` -> ``(n_terms, k)``)."""
        return self._projector @ np.asarray(d, float)

    def evaluate(self, c) -> np.ndarray:
        """The fitted surface at the sample points."""
        return self.basis @ np.asarray(c, float)
