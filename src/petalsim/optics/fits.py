"""FITS files of an optical path difference map, as poppy and hcipy read them.

The OPD image ``(n, n)`` [m] (row index along +y, column along +x, FITS's lower-left origin)
with ``BUNIT = 'meter'`` and ``PIXELSCL`` [m/pixel], the keywords poppy's
``FITSOpticalElement`` reads, and ``DIAM`` [m], ``WAVELEN`` [m] and whatever else the caller
adds; its 0/1 transmission in a second file of the same shape; further images (a surface
error, a segment map) as extra HDUs of the OPD file. Needs astropy (the ``optics`` extra).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError


def _fits():
    try:
        from astropy.io import fits
    except ImportError:                                  # pragma: no cover - depends on the install
        raise InputError("FITS export: needs astropy (pip install 'petalsim[optics]')") from None
    return fits


def write_opd_fits(folder, opd, transmission, pixel_scale: float, diameter: float,
                   wavelength: float, header: dict | None = None, extra: dict | None = None,
                   names=("opd.fits", "transmission.fits")) -> list[Path]:
    """Write ``folder/opd.fits`` (``opd (n, n)`` [m], extra images as named HDUs: name ->
    ``(array, BUNIT, comment)``) and ``folder/transmission.fits`` (0/1); ``header``: further
    keywords (name -> value or ``(value, comment)``). Returns the two paths."""
    fits = _fits()
    folder = Path(folder)
    cards = {"BUNIT": ("meter", "OPD unit"), "PIXELSCL": (float(pixel_scale), "pixel scale [m/pixel]"),
             "DIAM": (float(diameter), "aperture diameter [m]"),
             "WAVELEN": (float(wavelength), "wavelength of the scenario's Strehl ratio [m]"),
             **(header or {})}
    hdr = fits.Header()
    for key, value in cards.items():
        hdr[key] = value
    primary = fits.PrimaryHDU(np.asarray(opd, float), header=hdr)
    hdus = [primary]
    for name, (data, unit, comment) in (extra or {}).items():
        h = fits.Header()
        h["BUNIT"], h["PIXELSCL"], h["COMMENT"] = unit, float(pixel_scale), comment
        hdus.append(fits.ImageHDU(np.asarray(data), header=h, name=name))
    paths = [folder / names[0], folder / names[1]]
    fits.HDUList(hdus).writeto(paths[0], overwrite=True)
    thdr = hdr.copy()
    thdr["BUNIT"] = ("", "transmission (0 or 1)")
    fits.PrimaryHDU(np.asarray(transmission, float), header=thdr).writeto(paths[1], overwrite=True)
    return paths
