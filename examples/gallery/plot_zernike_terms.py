"""
Zernike terms on the unit disk
==============================

The first Noll terms as petalsim evaluates them (:func:`petalsim.optics.zernike_basis`), each of
unit RMS over the disk: the basis of the ``zernike`` coefficients of the aperture's OPD.
"""
import matplotlib.pyplot as plt
import numpy as np

from petalsim.optics import zernike_basis, zernike_name

n = 101
x = np.linspace(-1.0, 1.0, n)
X, Y = np.meshgrid(x, x)
inside = X ** 2 + Y ** 2 <= 1.0
Z = zernike_basis(9, X[inside], Y[inside], 1.0)
fig, axes = plt.subplots(3, 3, figsize=(7, 7))
for j, ax in enumerate(axes.flat):
    image = np.full((n, n), np.nan)
    image[inside] = Z[:, j]
    ax.imshow(image, origin="lower", cmap="RdBu_r", vmin=-3, vmax=3)
    ax.set_title(f"Z{j + 1} {zernike_name(j + 1)}", fontsize=8)
    ax.set_axis_off()
fig.tight_layout()
print("RMS of each term on the pixels:", np.round(np.sqrt((Z ** 2).mean(axis=0)), 3))
