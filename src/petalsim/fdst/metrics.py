"""What the F-DST user asks of a run: pointing, opening radius, elastic deformation, surface RMS.

Pure functions of positions; the run loop (:mod:`petalsim.fdst.run`) feeds them the current
state of the bodies. ``VARIABLES`` is the catalogue of everything written to ``results.nc``:
name -> (dimensions after ``time``, SI units, long name).

"Deformation" is *elastic* deformation, each body measured against its own rigid frame:

* ``q0_deformation``: the petal rim midpoint Q0's displacement relative to the rigid motion of
  that petal's root (its hinge bracket, bonded along the petal's hinge edge), along the optical
  axis carried by that root frame (the petal's +z of the deployed mirror, folded with it);
* ``jq0_deformation``: the octagon edge midpoint JQ0's displacement relative to the hub frame,
  along the hub's optical axis;
* ``surface_rms``: per sub-mirror, the area-weighted RMS (element quadrature points, reference
  area) of the deviation along the reference normal after removing the sub-mirror's rigid
  motion by an area-weighted best fit (Kabsch);
* ``surface_rms_total``: the deployed aperture (center mirror and the eight petals, NaN while a
  petal is not deployed) against the ideal paraboloid carried by the hub frame, the deviation
  along the paraboloid's normal, area weighted; ``surface_rms_total_ptt`` the same after removing
  the aperture's best-fit piston, tip and tilt;
* the optics of the deployed aperture (``zernike``, ``wavefront_rms``, ``strehl``,
  ``strehl_psf``, ``segment_piston/tip/tilt``): defined in :mod:`petalsim.fdst.optics`.
"""
from __future__ import annotations

import numpy as np

from ..mbs.rotation import rigid_fits

VARIABLES: dict[str, tuple[tuple[str, ...], str, str]] = {
    "opening_angle": (("petal",), "rad", "opening angle of the hinge (0 folded, the fold angle when deployed)"),
    "opening_rate": (("petal",), "rad s-1", "time derivative of opening_angle (positive while opening)"),
    "opening_accel": (("petal",), "rad s-2", "second time derivative of opening_angle"),
    "hinge_angle": (("petal",), "rad", "fold angle still to go (the fold angle at the start, 0 deployed)"),
    "hinge_torque": (("petal",), "N m", "drive torque on the petal about its hinge, positive opening (the library's joint torque)"),
    "opening_radius": ((), "m", "outer radius of the mirror in the plane normal to the optical axis"),
    "petal_opening_radius": (("petal",), "m", "distance of each petal's rim midpoint Q0 from the optical axis"),
    "q0_deformation": (("petal",), "m", "elastic deformation of Q0 (petal rim midpoint) relative to the rigid motion of the petal's root (hinge bracket), along the optical axis carried by that frame"),
    "jq0_deformation": (("petal",), "m", "elastic deformation of JQ0 (center mirror edge midpoint at the hinge) relative to the hub frame, along the hub's optical axis"),
    "hinge_z_displacement": (("petal",), "m", "z displacement of the hinge joint JQ0"),
    "pointing_deviation": ((), "rad", "angle of the optical axis from its initial direction"),
    "pointing_deviation_x": ((), "rad", "rotation of the optical axis about the x axis"),
    "pointing_deviation_y": ((), "rad", "rotation of the optical axis about the y axis"),
    "mirror_center_displacement": (("xyz",), "m", "displacement of the mirror vertex"),
    "satellite_displacement": (("xyz",), "m", "displacement of the satellite body centre"),
    "center_force": (("xyz",), "N", "force from the mirror on the shaft (or the fixed support)"),
    "surface_rms": (("submirror",), "m", "area-weighted RMS normal deviation of each sub-mirror from its reference shape after removing its best-fit rigid motion"),
    "surface_rms_total": ((), "m", "area-weighted RMS deviation of the deployed aperture from the ideal paraboloid carried by the hub, along its normal (NaN while a petal is not deployed)"),
    "surface_rms_total_ptt": ((), "m", "surface_rms_total after removing the aperture's best-fit piston, tip and tilt"),
    "zernike": (("noll",), "m", "Noll Zernike coefficients of the surface error normal to the ideal paraboloid over the aperture disk, area-weighted least-squares fit on the segmented domain the shells cover (NaN while a petal is not deployed)"),
    "wavefront_rms": ((), "m", "RMS wavefront error (twice the axial surface error, normal incidence) after removing piston, tip and tilt"),
    "strehl": ((), "1", "Strehl ratio at optics.wavelength, extended Marechal approximation"),
    "strehl_psf": ((), "1", "Strehl ratio at optics.wavelength, peak of the FFT point-spread function of the gridded pupil (NaN unless optics.psf)"),
    "segment_piston": (("petal",), "m", "piston of each petal's surface relative to the best-fit whole mirror (normal to the paraboloid)"),
    "segment_tip": (("petal",), "rad", "slope along x of each petal's surface relative to the best-fit whole mirror"),
    "segment_tilt": (("petal",), "rad", "slope along y of each petal's surface relative to the best-fit whole mirror"),
    "petal_deployed": (("petal",), "1", "1 when the petal is at its deployed angle (within 0.01 deg), else 0"),
    "energy": ((), "J", "total mechanical energy (kinetic + strain + spring)"),
    "momentum_linear": (("xyz",), "kg m s-1", "linear momentum of the whole system"),
    "momentum_angular": (("xyz",), "kg m2 s-1", "angular momentum about the origin"),
    "center_of_mass": (("xyz",), "m", "centre of mass of the whole system"),
    "constraint_violation": ((), "m", "max |Phi| over position-level constraints"),
    "newton_iterations": ((), "1", "Newton iterations of the last step"),
}


def rigid_fit(X: np.ndarray, x: np.ndarray, w: np.ndarray | None = None):
    """Best rigid motion ``x ~ R X + t`` in the least-squares sense (Kabsch). Returns ``R, t``."""
    w = np.ones(len(X)) if w is None else np.asarray(w, float)
    R, t = rigid_fits([(X, x, w)])
    return R[0], t[0]


#: a petal counts as deployed within this angle of its deployed stop [rad] (0.01 deg)
DEPLOYED_TOLERANCE = np.radians(0.01)


def surface_rms(X: np.ndarray, N: np.ndarray, x: np.ndarray, w: np.ndarray | None = None) -> float:
    """RMS of the normal deviation of points ``x (n, 3)`` from their reference positions ``X``
    with unit normals ``N``, after removing the best-fit rigid motion, weighted by the areas ``w
    (n,)`` of the points (quadrature weights; equal weights if None) [m]."""
    w = np.ones(len(X)) if w is None else np.asarray(w, float)
    return float(surface_rms_many([(X, N, x, w)])[0])


def surface_rms_many(items) -> np.ndarray:
    """:func:`surface_rms` of several surfaces ``items = [(X, N, x, w), ...]`` (``(n_i, 3)``
    points, normals, current points and ``(n_i,)`` weights each)."""
    X, N, x, w = (np.concatenate([np.asarray(it[k], dtype=float) for it in items]) for k in range(4))
    start = np.cumsum([0] + [len(it[0]) for it in items]).astype(np.int64)
    return surface_rms_stacked(X, N, x, w, start)


def surface_rms_stacked(X, N, x, w, start) -> np.ndarray:
    """:func:`surface_rms` of the surfaces stacked in ``X, N, x (n, 3)``, ``w (n,)``, surface
    ``k`` the rows ``start[k]:start[k + 1]``: one compiled pass per surface (weighted centroids,
    the Kabsch cross-covariance, its 3 x 3 SVD, the deviations), as the output path evaluates the
    nine sub-mirrors at every frame (0.55 ms in NumPy for the telescope's 9216 points)."""
    from ._metrics_numba import surface_rms_kernel
    return surface_rms_kernel(np.ascontiguousarray(X, dtype=float), np.ascontiguousarray(N, dtype=float),
                              np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(w, dtype=float),
                              np.asarray(start, dtype=np.int64))


def paraboloid_deviation(y: np.ndarray, focal_length: float) -> np.ndarray:
    """Signed distance ``(n,)`` [m] of points ``y (n, 3)`` (in the frame of the ideal mirror:
    vertex at the origin, axis +z) from the paraboloid ``z = r^2/(4f)`` along its normal, positive
    toward the focus; first order in the deviation, ``(z - r^2/4f) / sqrt(1 + r^2/(4 f^2))``."""
    r2 = y[:, 0] ** 2 + y[:, 1] ** 2
    return (y[:, 2] - r2 / (4.0 * focal_length)) / np.sqrt(1.0 + r2 / (4.0 * focal_length ** 2))


def weighted_rms(d: np.ndarray, w: np.ndarray, xy: np.ndarray | None = None) -> float:
    """Area-weighted RMS of ``d (n,)``; with plan coordinates ``xy (n, 2)`` after removing the
    weighted least-squares piston + tip + tilt ``a + b x + c y`` (its 3 x 3 normal equations, in
    coordinates about the weighted centroid, where they are well conditioned; compiled, as the
    output path evaluates it at every deployed frame)."""
    from ._metrics_numba import weighted_rms_kernel
    d = np.ascontiguousarray(d, dtype=float)
    w = np.ascontiguousarray(w, dtype=float)
    if xy is None:
        return float(weighted_rms_kernel(d, w, np.zeros((1, 2)), False))
    return float(weighted_rms_kernel(d, w, np.ascontiguousarray(xy, dtype=float), True))


def pointing(axis0: np.ndarray, axis: np.ndarray) -> tuple[float, float, float]:
    """Angle between the optical axes [rad] and the small-rotation components about x and y,
    both measured in the initial frame where ``axis0`` is +z."""
    c = float(np.clip(axis0 @ axis / (np.linalg.norm(axis0) * np.linalg.norm(axis)), -1.0, 1.0))
    return float(np.arccos(c)), float(np.arctan2(-axis[1], axis[2])), float(np.arctan2(axis[0], axis[2]))


def distance_from_axis(points: np.ndarray, origin: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Distance of ``points (n, 3)`` from the line through ``origin`` along unit ``axis``."""
    d = points - origin
    return np.linalg.norm(d - np.outer(d @ axis, axis), axis=1)
