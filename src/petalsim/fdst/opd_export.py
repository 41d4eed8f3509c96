"""The aperture's optical path difference map of a finished run, for poppy, WebbPSF and hcipy.

:func:`opd_map` rebuilds, from the surface map points a run keeps in ``results.nc``
(:func:`petalsim.fdst.optics.write_surface_maps`), the on-axis OPD ``2 e_n cos(alpha)`` [m]
(positive where the wavefront leads, poppy's sign) on a pupil grid of any size, zero outside
the aperture; :func:`export_opd` writes it as FITS (:mod:`petalsim.optics.fits`).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .optics import map_geometry_of

#: the pupil grid sizes an export accepts (pixels across the aperture diameter)
SAMPLES_RANGE = (32, 2048)

#: the OPD's definition, as written into the FITS header
DEFINITION = ("on-axis OPD 2 e_n cos(alpha), tan(alpha) = r/2f, e_n the surface error along the "
              "ideal paraboloid's normal; positive where the wavefront leads; 0 outside the aperture")


@dataclass
class OpdMap:
    """An OPD map on an ``n x n`` pupil grid: ``opd`` [m] (zero outside), ``transmission`` (0/1),
    ``surface`` (normal surface error [m], NaN outside), ``segment`` (1 = C, 2..9 = A1..A8, 0
    outside), at ``time`` [s]; ``pixel_scale`` [m/pixel], ``diameter`` [m] (the grid's width)
    and ``wavelength`` [m] of the run's Strehl ratio."""

    opd: np.ndarray
    transmission: np.ndarray
    surface: np.ndarray
    segment: np.ndarray
    time: float
    pixel_scale: float
    diameter: float
    wavelength: float

    def rms(self) -> float:
        """RMS [m] of the OPD over the transmitting pixels after removing its least-squares
        piston, tip and tilt there (the pixel counterpart of ``wavefront_rms``)."""
        n = self.opd.shape[0]
        x = (np.arange(n) + 0.5 - 0.5 * n) * self.pixel_scale
        X, Y = np.meshgrid(x, x)
        inside = self.transmission > 0
        G = np.column_stack([np.ones(inside.sum()), X[inside], Y[inside]])
        d = self.opd[inside]
        r = d - G @ np.linalg.lstsq(G, d, rcond=None)[0]
        return float(np.sqrt(np.mean(r ** 2)))

    def strehl(self, pad: int = 4) -> float:
        """Peak of the FFT point-spread function over the unaberrated pupil's (zero padding
        ``pad``): :func:`petalsim.optics.fft_strehl` of this map."""
        from ..optics import fft_strehl
        return fft_strehl(self.transmission > 0, self.opd, self.wavelength, pad)


def _dataset(results):
    if isinstance(results, (str, Path)):
        path = Path(results)
        if not path.is_file():
            raise InputError(f"results: {path} is not a file")
        from ..io.netcdf import open_results
        return open_results(path)
    return results


def _map_index(ds, time: float) -> int:
    times = np.asarray(ds["map_time"].values, float)
    t = np.asarray(ds["time"].values, float)
    half_output = 0.5 * float(np.median(np.diff(t))) if t.size > 1 else 0.0
    k = int(np.argmin(np.abs(times - time)))
    if not np.isfinite(time) or abs(times[k] - time) > half_output + 1e-9:
        listed = ", ".join(f"{v:g}" for v in times)
        raise InputError(f"time: no surface map at {time:g} s; the run kept maps at {listed} s "
                         "(optics.map_times)")
    return k


def opd_map(results, time: float, samples: int | None = None) -> OpdMap:
    """The OPD map of ``results`` (a ``results.nc`` path or its Dataset) at the kept surface map
    nearest ``time`` [s] (within half an output interval), on ``samples`` pixels across the
    aperture diameter (default: the run's ``optics.pupil_samples``)."""
    ds = _dataset(results)
    if "map_normal_error" not in ds.data_vars:
        raise InputError("results: no surface maps in this file (no output with every petal "
                         "deployed and the optics enabled)")
    k = _map_index(ds, float(time))
    n = ds.sizes["pupil_x"] if samples is None else samples
    lo, hi = SAMPLES_RANGE
    if isinstance(n, bool) or int(n) != n or not lo <= n <= hi:
        raise InputError(f"samples: must be a whole number of pixels in {lo}..{hi}, got {samples!r}")
    n = int(n)
    geo = map_geometry_of(ds)
    g = geo.grid(n)
    e_n = np.asarray(ds["map_normal_error"].values[k], float)
    surface = g.image(e_n)
    return OpdMap(np.nan_to_num(g.image(geo.opd(e_n))), g.mask.astype(float), surface,
                  geo.segment_map(n), float(ds["map_time"].values[k]), g.pixel, 2.0 * g.radius,
                  float(ds.attrs["optics_wavelength"]))


def export_opd(results, time: float, out, samples: int | None = None, extras: bool = True) -> list[Path]:
    """Write :func:`opd_map` as ``out/opd.fits`` (with the surface error and the segment map as
    HDUs ``SURFACE`` and ``SEGMENT`` unless ``extras`` is false) and ``out/transmission.fits``;
    ``out`` is created. Returns the two paths."""
    from ..optics.fits import write_opd_fits
    m = opd_map(results, time, samples)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"out: {out} exists and is not a directory")
    if not out.parent.is_dir():
        raise InputError(f"out: the parent directory of {out} does not exist")
    out.mkdir(exist_ok=True)
    header = {"MAPTIME": (m.time, "simulated time of the map [s]"), "OPDDEF": DEFINITION,
              "ORIGIN": "petalsim"}
    extra = {}
    if extras:
        extra = {"SURFACE": (np.nan_to_num(m.surface), "meter", "surface error along the normal, 0 outside"),
                 "SEGMENT": (m.segment.astype(np.int16), "", "sub-mirror: 1 = C, 2..9 = A1..A8, 0 outside")}
    return write_opd_fits(out, m.opd, m.transmission, m.pixel_scale, m.diameter, m.wavelength,
                          header, extra)
