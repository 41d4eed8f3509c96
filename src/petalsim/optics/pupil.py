"""The pupil of a mirror on a square grid, its point-spread function and the Strehl ratio.

The pupil function of a wavefront carrying the optical path difference ``W`` [m] (positive where
it leads) is ``P exp(2 pi i W / lambda)`` with ``P`` the aperture's indicator. The far-field point-spread function is ``|F[P exp(i phi)]|^2`` (Fraunhofer; Goodman,
*Introduction to Fourier Optics*, ch. 4); the Strehl ratio is its peak over the peak of the
unaberrated pupil's, ``|F[P]|^2(0) = (sum P)^2``. For small aberrations it approaches the
extended Marechal approximation ``S = exp(-(2 pi sigma_W / lambda)^2)`` (Mahajan 1983, JOSA 73,
860), ``sigma_W`` the RMS wavefront error with piston, tip and tilt removed.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import ConvexHull, Delaunay, cKDTree


def marechal_strehl(wavefront_rms, wavelength: float):
    """Extended Marechal approximation ``exp(-(2 pi sigma / lambda)^2)`` of the Strehl ratio for
    an RMS wavefront error ``sigma`` [m] (piston, tip and tilt removed) at ``wavelength`` [m]."""
    return np.exp(-(2.0 * np.pi * np.asarray(wavefront_rms, float) / wavelength) ** 2)


def psf(mask: np.ndarray, wavefront: np.ndarray, wavelength: float, pad: int = 4) -> np.ndarray:
    """Point-spread function ``(pad n, pad n)`` of a pupil ``mask (n, n)`` (bool) carrying the
    ``wavefront (n, n)`` [m] (ignored outside the mask), normalized so that the unaberrated
    pupil's peak is 1 (so its maximum is the Strehl ratio). Zero padding by ``pad`` samples the
    focal plane at ``lambda / (pad D)``, fine enough that the peak is not missed between pixels."""
    n = mask.shape[0]
    field = np.zeros((pad * n, pad * n), complex)
    phase = 2.0 * np.pi * np.where(mask, np.nan_to_num(wavefront), 0.0) / wavelength
    field[:n, :n] = np.where(mask, np.exp(1j * phase), 0.0)
    intensity = np.abs(np.fft.fft2(field)) ** 2
    return np.fft.fftshift(intensity) / float(mask.sum()) ** 2


def fft_strehl(mask: np.ndarray, wavefront: np.ndarray, wavelength: float, pad: int = 4) -> float:
    """Strehl ratio from the peak of :func:`psf`."""
    return float(psf(mask, wavefront, wavelength, pad).max())


def phase_step(wavefront: np.ndarray, owner: np.ndarray, wavelength: float) -> float:
    """The largest difference of ``wavefront (n, n)`` [m] between neighbouring pixels (along a
    row or a column) of the same part, ``owner (n, n)`` >= 0 (-1 outside the aperture), in
    waves at ``wavelength`` [m]; 0 with no such pair.

    The pupil grid samples the phase without aliasing while this stays below half a wave: a
    local tilt of more than half a wave per pixel diffracts light beyond the focal field the FFT
    represents (``n lambda / 2D`` from the axis) and folds it back (Nyquist). Steps across a
    gap or between parts are excluded: there each pixel's phase is exact, a step is no
    sampling of a slope."""
    w = np.asarray(wavefront, float)
    steps = [0.0]
    for axis in (0, 1):
        a, b = (w[:-1], w[1:]) if axis == 0 else (w[:, :-1], w[:, 1:])
        oa, ob = (owner[:-1], owner[1:]) if axis == 0 else (owner[:, :-1], owner[:, 1:])
        same = (oa >= 0) & (oa == ob)
        if same.any():
            steps.append(float(np.abs(a - b)[same].max()))
    return max(steps) / float(wavelength)


def points_in_quads(px: np.ndarray, py: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Which plan points ``(px, py)`` lie in at least one convex quadrilateral ``quads (q, 4, 2)``
    (corners in order, either orientation). Each quadrilateral tests only the points in its
    x-range (points sorted by x once)."""
    x, y = np.ravel(px), np.ravel(py)
    order = np.argsort(x, kind="stable")
    xs = x[order]
    inside = np.zeros(x.size, bool)
    quads = np.asarray(quads, float)
    tol = 1e-12 * max(1.0, float(np.abs(quads).max()))
    for Q in quads:
        lo, hi = np.searchsorted(xs, [Q[:, 0].min() - tol, Q[:, 0].max() + tol])
        idx = order[lo:hi]
        idx = idx[(y[idx] >= Q[:, 1].min() - tol) & (y[idx] <= Q[:, 1].max() + tol)]
        if not idx.size:
            continue
        E = np.roll(Q, -1, axis=0) - Q                               # (4, 2) edges
        cr = (E[:, None, 0] * (y[idx][None, :] - Q[:, None, 1])
              - E[:, None, 1] * (x[idx][None, :] - Q[:, None, 0]))     # (4, k)
        hit = np.all(cr >= -tol, axis=0) | np.all(cr <= tol, axis=0)
        inside[idx[hit]] = True
    return inside.reshape(np.shape(px))


class PupilGrid:
    """An ``n x n`` grid of pixel centres over the square ``[-radius, radius]^2`` [m], the
    aperture ``mask (n, n)`` and the linear interpolation from scattered samples to the pixels
    inside: ``W (n_inside, p)``.

    ``quads``: the plan-view quadrilaterals ``(q, 4, 2)`` of the surface, ``points (p, 2)`` the
    samples. With ``parts`` (a list of ``(quad indices, sample slice)``, one per segment of a
    segmented mirror) each pixel belongs to the segment whose quadrilateral contains it and is
    interpolated from that segment's samples only (barycentric on their Delaunay triangles, the
    nearest of them for a pixel beyond their hull), so that the steps between segments stay
    steps; without, the surface is one segment."""

    def __init__(self, radius: float, n: int, quads: np.ndarray, points: np.ndarray, parts=None):
        self.radius, self.n = float(radius), int(n)
        self.pixel = 2.0 * self.radius / self.n
        self.x = self.centres(self.radius, self.n)
        X, Y = np.meshgrid(self.x, self.x)            # [row = y, column = x]
        quads = np.asarray(quads, float)
        points = np.asarray(points, float)
        if parts is None:
            parts = [(np.arange(len(quads)), slice(0, len(points)))]
        owner = np.full(X.shape, -1)
        for k, (qi, _) in enumerate(parts):
            hit = points_in_quads(X, Y, quads[qi]) & (owner < 0)
            owner[hit] = k
        #: the part (index into ``parts``) of each pixel ``(n, n)``, -1 outside the aperture
        self.owner = owner
        self.mask = owner >= 0
        inside = np.flatnonzero(self.mask.ravel())
        targets = np.column_stack([X.ravel()[inside], Y.ravel()[inside]])
        rows, cols, vals = [], [], []
        for k, (_, sl) in enumerate(parts):
            sel = np.flatnonzero(owner.ravel()[inside] == k)
            if not sel.size:
                continue
            W = self._interpolation(points[sl], targets[sel]).tocoo()
            rows.append(sel[W.row])
            cols.append(sl.start + W.col)
            vals.append(W.data)
        self.W = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                               shape=(len(targets), len(points)))

    @staticmethod
    def centres(radius: float, n: int) -> np.ndarray:
        """Pixel-centre coordinates ``(n,)`` [m] along x (and y) of an ``n``-pixel grid."""
        return float(radius) * ((np.arange(int(n)) + 0.5) * 2.0 / int(n) - 1.0)

    @staticmethod
    def _interpolation(points, targets) -> sp.csr_matrix:
        tri = Delaunay(points)
        # the simplex search is slow for targets beyond the hull: those are told apart first by
        # the hull's half-planes (and take the nearest sample below)
        eq = ConvexHull(points).equations                        # (h, 3): a x + b y + c <= 0 inside
        tol = 1e-12 * max(1.0, float(np.abs(points).max()))
        beyond = (targets @ eq[:, :2].T + eq[:, 2] > tol).any(axis=1)
        simplex = np.full(len(targets), -1)
        simplex[~beyond] = tri.find_simplex(targets[~beyond])
        rows, cols, vals = [], [], []
        ok = simplex >= 0
        T = tri.transform[simplex[ok]]                          # (k, 3, 2)
        b = np.einsum("kij,kj->ki", T[:, :2], targets[ok] - T[:, 2])
        bary = np.column_stack([b, 1.0 - b.sum(axis=1)])
        idx = np.flatnonzero(ok)
        rows.append(np.repeat(idx, 3))
        cols.append(tri.simplices[simplex[ok]].ravel())
        vals.append(bary.ravel())
        out = np.flatnonzero(~ok)
        if out.size:
            _, near = cKDTree(points).query(targets[out])
            rows.append(out)
            cols.append(near)
            vals.append(np.ones(out.size))
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(len(targets), len(points)))

    def image(self, samples: np.ndarray) -> np.ndarray:
        """The samples ``(p,)`` interpolated on the grid ``(n, n)``, NaN outside the aperture."""
        out = np.full((self.n, self.n), np.nan)
        out[self.mask] = self.W @ np.asarray(samples, float)
        return out
