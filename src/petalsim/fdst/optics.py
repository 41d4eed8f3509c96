"""Optics of the deployed F-DST aperture, from the shells themselves (definitions in
:mod:`petalsim.fdst.metrics` and ``docs/model.md``).

Samples: the 4 x 4 Gauss points of every element of the nine sub-mirrors, their reference
(deployed, stress-free) plan positions ``(x, y)`` in the frame of the ideal mirror and their
areas. At every output frame with all petals deployed, the current points are taken back into
the frame of the ideal paraboloid carried by the hub, and

* the surface error ``e_n`` is their distance from the paraboloid along its normal (positive
  toward the focus), the axial error ``e_z = z - r^2 / 4f``;
* ``zernike``: the area-weighted least-squares Noll coefficients of ``e_n`` over the disk of the
  aperture radius, fitted on the segmented domain the shells cover (the hub hole and the gaps
  left by the plan-view outline are not filled in: the terms are not orthogonal there, and the
  fit's Gram-matrix condition number is written as the attribute ``zernike_condition``);
* ``wavefront_rms``: the RMS of ``W = 2 e_z`` (normal incidence) after removing its area-weighted
  best-fit piston, tip and tilt; ``strehl`` the extended Marechal estimate at the scenario's
  wavelength, and ``strehl_psf`` (with ``optics.psf``) the peak of the FFT point-spread function
  of the gridded pupil carrying that wavefront;
* ``segment_piston``, ``segment_tip``, ``segment_tilt`` (per petal): the area-weighted plane
  ``p + t_x (x - x_k) + t_y (y - y_k)`` fitted on petal ``k`` (centroid ``x_k, y_k``) to ``e_n``
  after removing the whole aperture's best-fit piston, tip and tilt: the co-phasing errors of a
  segmented mirror, piston [m] and slopes [rad] along x (tip) and y (tilt).

The Zernike argument is the reference plan position of each sample (the in-plane motion of the
shell, below a millimetre, moves a sample by a negligible fraction of the aperture), so the
least-squares projector is computed once.
"""
from __future__ import annotations

import numpy as np

from ..optics import PupilGrid, ZernikeFit, fft_strehl, marechal_strehl

def _plane_projector(xy: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``(3, p)`` area-weighted least-squares projector on ``a + b x + c y`` (x, y about the
    weighted centroid, so that ``a`` is the mean)."""
    c = (w @ xy) / w.sum()
    G = np.column_stack([np.ones(len(xy)), xy - c])
    return np.linalg.solve(G.T @ (G * w[:, None]), (G * w[:, None]).T)


class ApertureOptics:
    """The optics of one state of the deployed aperture (see the module docstring).

    ``rules``: the sub-mirrors' :class:`~petalsim.elements.kirchhoff.SurfaceRule` (C, A1..A8);
    ``meshes``: their deployed meshes (for the pupil outline); ``spec``: the scenario's
    :class:`~petalsim.fdst.scenario.Optics`."""

    def __init__(self, rules, meshes, focal_length: float, radius: float, spec):
        self.spec = spec
        self.focal_length = float(focal_length)
        self.radius = float(radius)
        pts = [rule.points.reshape(-1, 3) for rule in rules]
        w = [rule.weights.ravel() for rule in rules]
        self.xy = np.vstack([p[:, :2] for p in pts])
        self.w = np.concatenate(w)
        self.zfit = ZernikeFit(self.xy[:, 0], self.xy[:, 1], self.w, self.radius, spec.n_zernike)
        self.ptt = _plane_projector(self.xy, self.w)
        self._xy_centred = self.xy - (self.w @ self.xy) / self.w.sum()
        bounds = np.cumsum([0] + [len(p) for p in pts])
        self.segments = [slice(bounds[k], bounds[k + 1]) for k in range(1, len(pts))]
        self.segment_fits = [_plane_projector(self.xy[s], self.w[s]) for s in self.segments]
        quads = [mesh.nodes[mesh.quads][:, :, :2] for mesh in meshes]
        q0 = np.cumsum([0] + [len(q) for q in quads])
        parts = [(np.arange(q0[k], q0[k + 1]), slice(bounds[k], bounds[k + 1])) for k in range(len(quads))]
        self.grid = PupilGrid(self.radius, spec.pupil_samples, np.vstack(quads), self.xy, parts)

    def errors(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normal and axial surface errors ``(p,)`` [m] of current points ``y (p, 3)`` given in the
        ideal mirror's frame."""
        r2 = y[:, 0] ** 2 + y[:, 1] ** 2
        ez = y[:, 2] - r2 / (4.0 * self.focal_length)
        return ez / np.sqrt(1.0 + r2 / (4.0 * self.focal_length ** 2)), ez

    def remove_ptt(self, d: np.ndarray) -> np.ndarray:
        c = self.ptt @ d
        return d - c[0] - self._xy_centred @ c[1:]

    def __call__(self, y: np.ndarray) -> dict:
        en, ez = self.errors(y)
        wfe = 2.0 * self.remove_ptt(ez)
        sigma = float(np.sqrt(self.w @ wfe ** 2 / self.w.sum()))
        residual = self.remove_ptt(en)
        seg = np.array([F @ residual[s] for F, s in zip(self.segment_fits, self.segments)])
        out = {"zernike": self.zfit.coefficients(en), "wavefront_rms": sigma,
               "strehl": float(marechal_strehl(sigma, self.spec.wavelength)),
               "segment_piston": seg[:, 0], "segment_tip": seg[:, 1], "segment_tilt": seg[:, 2]}
        if self.spec.psf:
            out["strehl_psf"] = fft_strehl(self.grid.mask, self.grid.image(wfe), self.spec.wavelength)
        return out

    def surface_map(self, y: np.ndarray) -> np.ndarray:
        """The normal surface error on the pupil grid ``(n, n)`` [m] (NaN outside the aperture)."""
        return self.grid.image(self.errors(y)[0])

    @staticmethod
    def undeployed(n_zernike: int) -> dict:
        """The values while a petal is not deployed (no aperture yet): NaN."""
        nan8 = np.full(8, np.nan)
        return {"zernike": np.full(n_zernike, np.nan), "wavefront_rms": np.nan, "strehl": np.nan,
                "segment_piston": nan8, "segment_tip": nan8, "segment_tilt": nan8}
