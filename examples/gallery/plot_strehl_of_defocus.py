"""
Strehl ratio of a defocus: FFT against Marechal
===============================================

The FFT point-spread function's peak (:func:`petalsim.optics.fft_strehl`) of a disk pupil
carrying a defocus of growing RMS, against the extended Marechal approximation
(:func:`petalsim.optics.marechal_strehl`): they agree to a few per cent up to lambda/14.
"""
import matplotlib.pyplot as plt
import numpy as np

from petalsim.optics import fft_strehl, marechal_strehl, zernike

wavelength = 633e-9
n = 128
c = -1.0 + 2.0 / n * (np.arange(n) + 0.5)
X, Y = np.meshgrid(c, c)
mask = X ** 2 + Y ** 2 <= 1.0
defocus = np.where(mask, zernike(4, np.hypot(X, Y), np.arctan2(Y, X)), 0.0)
rms = np.linspace(0.0, wavelength / 8, 12)
fft = [fft_strehl(mask, a * defocus, wavelength) for a in rms]
fig, ax = plt.subplots(figsize=(5, 3.5))
ax.plot(rms / wavelength, fft, "o", label="FFT PSF peak")
ax.plot(rms / wavelength, marechal_strehl(rms, wavelength), label="extended Marechal")
ax.set_xlabel("RMS OPD [waves]")
ax.set_ylabel("Strehl ratio")
ax.legend()
fig.tight_layout()
