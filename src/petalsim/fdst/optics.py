"""Optics of the deployed F-DST aperture, from the shells themselves (definitions and formulas in
``docs/model.md``, section "Optics of the deployed aperture").

At every output frame with all petals deployed, the current points of the nine sub-mirrors are
taken back into the frame of the ideal paraboloid ``z = r^2 / 4f`` carried by the hub, and

* the surface error ``e_n`` is their distance from the paraboloid along its normal (positive
  toward the focus), the axial error ``e_z = z - r^2 / 4f``;
* the on-axis optical path difference is ``OPD = 2 e_n cos(alpha)`` (``tan alpha = r / 2f``,
  the angle between the normal and the axis: the incident and the reflected ray both make
  ``alpha`` with the normal), positive where the wavefront leads (poppy's convention: a surface
  moved toward the incoming light shortens the path);
* averages over the aperture are over the entrance pupil: each sample weighs its area projected
  on the plane normal to the axis, ``dA cos(alpha)``;
* ``wavefront_rms``: the RMS of the OPD after removing its pupil-weighted best-fit piston, tip
  and tilt; ``strehl`` its extended Marechal estimate at the scenario's wavelength;
* ``zernike``: the pupil-weighted least-squares Noll coefficients of the OPD [m of OPD] over the
  disk of the aperture radius, fitted on the segmented domain the shells cover (the hub hole and
  the gaps are not filled in: the terms are not orthogonal there, the fit's Gram-matrix
  condition number is the attribute ``zernike_condition``); ``zernike_surface`` the same fit of
  ``e_n`` [m of surface];
* ``strehl_psf``: the peak of the FFT point-spread function of the pupil grid carrying the OPD,
  NaN where that grid aliases the pupil phase (:func:`phase_step`);
* ``segment_piston``, ``segment_tip``, ``segment_tilt`` (per petal): the area-weighted plane
  ``p + t_x (x - x_k) + t_y (y - y_k)`` fitted on petal ``k`` (centroid ``x_k, y_k``) to ``e_n``
  after removing the whole aperture's best-fit piston, tip and tilt: the co-phasing errors of a
  segmented mirror, piston [m] and slopes [rad] along x (tip) and y (tilt).

Sampling: the integrals (RMS, fits, co-phasing) are over the solver's 4 x 4 Gauss points of every
element; the maps on the pupil grid (``surface_error_map``, the PSF, the OPD export) are
interpolated from :data:`MAP_RULE` x :data:`MAP_RULE` points per element, the element's own
interpolation evaluated there, so that the map's linear interpolation error is a quarter of the
Gauss points'. :func:`sampling` states both for every variable.

The Zernike argument is the reference plan position of each sample (the in-plane motion of the
shell, below a millimetre, moves a sample by a negligible fraction of the aperture), so the
least-squares projector is computed once.
"""
from __future__ import annotations

from dataclasses import dataclass
import numpy as np

from ..optics import PupilGrid, ZernikeFit, fft_strehl, marechal_strehl, phase_step

#: points per element side of the rule the pupil maps are interpolated from
MAP_RULE = 8
#: the solver's Gauss points per element side, where the integrals are taken
INTEGRAL_RULE = 4
#: the largest OPD step between neighbouring pixels of one segment, in waves, at which the pupil
#: grid still samples the phase (Nyquist: less than half a wave, see :func:`phase_step`)
ALIASING_LIMIT = 0.5


def _plane_projector(xy: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``(3, p)`` weighted least-squares projector on ``a + b x + c y`` (x, y about the
    weighted centroid, so that ``a`` is the mean)."""
    c = (w @ xy) / w.sum()
    G = np.column_stack([np.ones(len(xy)), xy - c])
    return np.linalg.solve(G.T @ (G * w[:, None]), (G * w[:, None]).T)


def obliquity(xy: np.ndarray, focal_length: float) -> np.ndarray:
    """``cos(alpha)`` at plan points ``xy (p, 2)`` [m] of the paraboloid ``z = r^2 / 4f``,
    ``tan alpha = r / 2f`` (the normal's angle from the axis)."""
    r2 = xy[:, 0] ** 2 + xy[:, 1] ** 2
    return 1.0 / np.sqrt(1.0 + r2 / (4.0 * focal_length ** 2))


def sampling(spec) -> dict:
    """name -> how each optics variable is sampled (the ``sampling`` attribute in results.nc)."""
    gauss = (f"{INTEGRAL_RULE} x {INTEGRAL_RULE} Gauss points of every shell element of C and "
             "A1..A8, weighted by their areas projected on the pupil")
    grid = (f"pupil grid of {spec.pupil_samples} x {spec.pupil_samples} pixels over the aperture "
            f"diameter, interpolated linearly from {MAP_RULE} x {MAP_RULE} points of every shell "
            "element (each pixel from its own sub-mirror)")
    return {"zernike": gauss, "zernike_surface": gauss, "wavefront_rms": gauss, "strehl": gauss,
            "strehl_psf": f"{grid}, zero-padded 4 x; NaN where the OPD step between neighbouring "
                          f"pixels of one sub-mirror exceeds {ALIASING_LIMIT} wave (psf_phase_step)",
            "psf_phase_step": grid,
            "segment_piston": gauss.replace("on the pupil", ""),
            "segment_tip": gauss.replace("on the pupil", ""),
            "segment_tilt": gauss.replace("on the pupil", ""),
            "surface_error_map": grid, "opd_map": grid}


class MapGeometry:
    """Where the pupil maps are sampled: the plan points ``xy (p, 2)`` [m] of the map rule, the
    sub-mirror of each ``segment (p,)`` (0 = C, 1..8 = A1..A8), the plan-view quadrilaterals
    ``quads (q, 4, 2)`` of the elements and their sub-mirror ``quad_segment (q,)``; ``radius``
    and ``focal_length`` [m] of the aperture. :meth:`grid` builds (once per size) the pupil grid
    that interpolates each pixel from its own sub-mirror's points."""

    def __init__(self, xy, segment, quads, quad_segment, radius: float, focal_length: float):
        self.xy = np.asarray(xy, float)
        self.segment = np.asarray(segment, int)
        self.quads = np.asarray(quads, float)
        self.quad_segment = np.asarray(quad_segment, int)
        self.radius, self.focal_length = float(radius), float(focal_length)
        self.obliquity = obliquity(self.xy, self.focal_length)
        self._grids = {}

    def grid(self, n: int) -> PupilGrid:
        """The ``n x n`` pupil grid over the aperture's square (cached per ``n``)."""
        if n not in self._grids:
            parts = []
            for k in np.unique(self.segment):
                pts = np.flatnonzero(self.segment == k)
                parts.append((np.flatnonzero(self.quad_segment == k), slice(pts[0], pts[-1] + 1)))
            self._grids[n] = PupilGrid(self.radius, n, self.quads, self.xy, parts)
        return self._grids[n]

    def segment_map(self, n: int) -> np.ndarray:
        """Sub-mirror of each pixel ``(n, n)``: 1 = C, 2..9 = A1..A8, 0 outside the aperture."""
        g = self.grid(n)
        return np.where(g.mask, g.owner + 1, 0)

    def opd(self, normal_error) -> np.ndarray:
        """On-axis OPD ``2 e_n cos(alpha)`` [m] of normal surface errors at the points."""
        return 2.0 * np.asarray(normal_error, float) * self.obliquity


@dataclass
class SurfaceMap:
    """The normal surface error ``normal_error (p,)`` [m] of one state at the map points of
    ``geometry`` (a :class:`MapGeometry`)."""

    normal_error: np.ndarray
    geometry: MapGeometry

    def surface_image(self, n: int) -> np.ndarray:
        """``e_n`` on the ``n x n`` pupil grid [m], NaN outside the aperture."""
        return self.geometry.grid(n).image(self.normal_error)

    def opd_image(self, n: int) -> np.ndarray:
        """The OPD on the ``n x n`` pupil grid [m], zero outside the aperture."""
        return np.nan_to_num(self.geometry.grid(n).image(self.geometry.opd(self.normal_error)))


class ApertureOptics:
    """The optics of one state of the deployed aperture (see the module docstring).

    ``rules``: the sub-mirrors' :class:`~petalsim.elements.kirchhoff.SurfaceRule` (C, A1..A8) of
    the integrals, ``map_rules`` those of the maps; ``meshes``: their deployed meshes (for the
    pupil outline); ``spec``: the scenario's :class:`~petalsim.fdst.scenario.Optics`."""

    def __init__(self, rules, map_rules, meshes, focal_length: float, radius: float, spec):
        self.spec = spec
        self.focal_length = float(focal_length)
        self.radius = float(radius)
        pts = [rule.points.reshape(-1, 3) for rule in rules]
        self.xy = np.vstack([p[:, :2] for p in pts])
        self.w = np.concatenate([rule.weights.ravel() for rule in rules])
        normal_z = np.concatenate([np.abs(rule.normals[..., 2]).ravel() for rule in rules])
        self.pupil_w = self.w * normal_z
        self.obliquity = obliquity(self.xy, self.focal_length)
        self.zfit = ZernikeFit(self.xy[:, 0], self.xy[:, 1], self.pupil_w, self.radius, spec.n_zernike)
        self._ptt_pupil = _plane_projector(self.xy, self.pupil_w)
        self._xy_pupil_centred = self.xy - (self.pupil_w @ self.xy) / self.pupil_w.sum()
        self.ptt = _plane_projector(self.xy, self.w)
        self._xy_centred = self.xy - (self.w @ self.xy) / self.w.sum()
        bounds = np.cumsum([0] + [len(p) for p in pts])
        self.segments = [slice(bounds[k], bounds[k + 1]) for k in range(1, len(pts))]
        self.segment_fits = [_plane_projector(self.xy[s], self.w[s]) for s in self.segments]
        quads = [mesh.nodes[mesh.quads][:, :, :2] for mesh in meshes]
        map_xy = [rule.points.reshape(-1, 3)[:, :2] for rule in map_rules]
        self.map_geometry = MapGeometry(
            np.vstack(map_xy), np.concatenate([np.full(len(p), k) for k, p in enumerate(map_xy)]),
            np.vstack(quads), np.concatenate([np.full(len(q), k) for k, q in enumerate(quads)]),
            self.radius, self.focal_length)

    @property
    def grid(self) -> PupilGrid:
        """The pupil grid of ``optics.pupil_samples`` pixels (from the map rule's points)."""
        return self.map_geometry.grid(self.spec.pupil_samples)

    def errors(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normal and axial surface errors ``(p,)`` [m] of current points ``y (p, 3)`` given in the
        ideal mirror's frame."""
        r2 = y[:, 0] ** 2 + y[:, 1] ** 2
        ez = y[:, 2] - r2 / (4.0 * self.focal_length)
        return ez / np.sqrt(1.0 + r2 / (4.0 * self.focal_length ** 2)), ez

    def remove_ptt(self, d: np.ndarray) -> np.ndarray:
        """``d`` less its area-weighted best-fit plane (surface areas: the co-phasing errors)."""
        c = self.ptt @ d
        return d - c[0] - self._xy_centred @ c[1:]

    def remove_pupil_ptt(self, d: np.ndarray) -> np.ndarray:
        """``d`` less its pupil-weighted best-fit plane (the wavefront error)."""
        c = self._ptt_pupil @ d
        return d - c[0] - self._xy_pupil_centred @ c[1:]

    def pupil_rms(self, d: np.ndarray) -> float:
        """Pupil-weighted RMS of ``d (p,)`` at the integration points."""
        return float(np.sqrt(self.pupil_w @ d ** 2 / self.pupil_w.sum()))

    def __call__(self, y: np.ndarray, y_map: np.ndarray | None = None) -> dict:
        """The optics variables of the integration points ``y (p, 3)`` in the ideal mirror's
        frame; with ``optics.psf`` also ``strehl_psf`` from the map points ``y_map``."""
        en, _ = self.errors(y)
        opd = 2.0 * en * self.obliquity
        sigma = self.pupil_rms(self.remove_pupil_ptt(opd))
        residual = self.remove_ptt(en)
        seg = np.array([F @ residual[s] for F, s in zip(self.segment_fits, self.segments)])
        out = {"zernike": self.zfit.coefficients(opd), "zernike_surface": self.zfit.coefficients(en),
               "wavefront_rms": sigma, "strehl": float(marechal_strehl(sigma, self.spec.wavelength)),
               "segment_piston": seg[:, 0], "segment_tip": seg[:, 1], "segment_tilt": seg[:, 2]}
        if self.spec.psf and y_map is not None:
            out.update(self.psf_strehl(self.surface_map(y_map).opd_image(self.spec.pupil_samples)))
        return out

    def psf_strehl(self, opd_image: np.ndarray) -> dict:
        """``strehl_psf`` of an OPD image on :attr:`grid` and its ``psf_phase_step`` [waves per
        pixel]; the Strehl ratio is NaN where the step exceeds :data:`ALIASING_LIMIT`."""
        lam = self.spec.wavelength
        g = self.grid
        step = phase_step(opd_image, g.owner, lam)
        s = fft_strehl(g.mask, opd_image, lam) if step <= ALIASING_LIMIT else np.nan
        return {"strehl_psf": s, "psf_phase_step": step}

    def surface_map(self, y_map: np.ndarray) -> SurfaceMap:
        """The normal surface error at the map points ``y_map (p, 3)`` (ideal mirror's frame)."""
        return SurfaceMap(self.errors(y_map)[0], self.map_geometry)

    @staticmethod
    def undeployed(n_zernike: int) -> dict:
        """The values while a petal is not deployed (no aperture yet): NaN."""
        nan8 = np.full(8, np.nan)
        return {"zernike": np.full(n_zernike, np.nan), "zernike_surface": np.full(n_zernike, np.nan),
                "wavefront_rms": np.nan, "strehl": np.nan,
                "segment_piston": nan8, "segment_tip": nan8, "segment_tilt": nan8}


def set_sampling_attrs(writer, spec) -> None:
    """Give every optics variable of a :class:`~petalsim.io.netcdf.ResultsWriter` its
    ``sampling`` attribute (:func:`sampling`), and the file the wavelength ``optics_wavelength``."""
    for name, text in sampling(spec).items():
        writer.set_variable_attrs(name, sampling=text)
    writer.set_attrs(optics_wavelength=spec.wavelength)


def set_phase_step_attr(writer, ds) -> None:
    """Record on ``strehl_psf`` the run's largest ``psf_phase_step`` [waves per pixel] as
    ``max_phase_step`` (its values are NaN in the frames where the step aliases the phase)."""
    if "psf_phase_step" in ds.data_vars and np.isfinite(ds["psf_phase_step"].values).any():
        writer.set_variable_attrs("strehl_psf", max_phase_step=float(np.nanmax(ds["psf_phase_step"].values)),
                                  aliasing_limit=ALIASING_LIMIT)


def write_surface_maps(writer, maps, n: int) -> None:
    """Set the surface maps ``maps`` (a list of ``(time [s], SurfaceMap)``) on ``writer``:
    ``surface_error_map`` and ``opd_map`` on the ``n x n`` pupil grid, ``pupil_segment``, and the
    map points' own values and geometry (``map_normal_error`` over ``map_point``, the points'
    plan position and sub-mirror, the elements' plan quadrilaterals), from which
    :func:`petalsim.fdst.opd_export.opd_map` builds a grid of any size."""
    geo = maps[0][1].geometry
    g = geo.grid(n)
    times = ([t for t, _ in maps], "s", "time of the map")
    pixel = {"pupil_x": (g.x, "m", "pixel centre x in the ideal mirror's frame"),
             "pupil_y": (g.x, "m", "pixel centre y in the ideal mirror's frame")}
    grid_dims = ("map_time", "pupil_y", "pupil_x")
    writer.set_static("surface_error_map", grid_dims, np.stack([m.surface_image(n) for _, m in maps]),
                      "m", "surface error normal to the ideal paraboloid on the pupil grid (NaN "
                      "outside the aperture)", coords={"map_time": times, **pixel})
    writer.set_static("opd_map", grid_dims, np.stack([m.opd_image(n) for _, m in maps]),
                      "m", "on-axis optical path difference 2 e_n cos(alpha) on the pupil grid, "
                      "positive where the wavefront leads (zero outside the aperture)",
                      coords={"map_time": times, **pixel})
    writer.set_static("pupil_segment", ("pupil_y", "pupil_x"), geo.segment_map(n), "1",
                      "sub-mirror of each pixel: 1 = C, 2..9 = A1..A8, 0 outside the aperture")
    writer.set_static("map_normal_error", ("map_time", "map_point"),
                      np.stack([m.normal_error for _, m in maps]), "m",
                      "surface error normal to the ideal paraboloid at the map points",
                      coords={"map_time": times})
    for name, values, unit, text in (
            ("map_point_x", geo.xy[:, 0], "m", "reference plan x of the map point"),
            ("map_point_y", geo.xy[:, 1], "m", "reference plan y of the map point"),
            ("map_point_segment", geo.segment, "1", "sub-mirror of the map point: 0 = C, 1..8 = A1..A8")):
        writer.set_static(name, ("map_point",), values, unit, text)
    writer.set_static("map_quad", ("map_quad", "corner", "plan"), geo.quads, "m",
                      "plan-view corners of every shell element (the aperture's outline)")
    writer.set_static("map_quad_segment", ("map_quad",), geo.quad_segment, "1",
                      "sub-mirror of the element: 0 = C, 1..8 = A1..A8")
    writer.set_attrs(focal_length=geo.focal_length, aperture_radius=geo.radius)


def map_geometry_of(ds) -> MapGeometry:
    """The :class:`MapGeometry` of a results Dataset's surface maps."""
    return MapGeometry(np.column_stack([ds["map_point_x"].values, ds["map_point_y"].values]),
                       ds["map_point_segment"].values, ds["map_quad"].values,
                       ds["map_quad_segment"].values, float(ds.attrs["aperture_radius"]),
                       float(ds.attrs["focal_length"]))
