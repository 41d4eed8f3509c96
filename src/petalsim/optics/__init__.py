"""Optics of a deformed mirror: Zernike decomposition of a surface error on a sampled (possibly
segmented and gapped) aperture, the pupil on a grid, its point-spread function and the Strehl
ratio. Generic: the F-DST binding is :mod:`petalsim.fdst.optics`."""
from .pupil import PupilGrid, fft_strehl, marechal_strehl, phase_step, points_in_quads, psf
from .zernike import ZernikeFit, noll_to_nm, zernike, zernike_basis, zernike_name

__all__ = ["PupilGrid", "ZernikeFit", "fft_strehl", "marechal_strehl", "noll_to_nm",
           "phase_step", "points_in_quads", "psf", "zernike", "zernike_basis", "zernike_name"]
