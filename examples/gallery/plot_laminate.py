"""
A laminate's stiffness
======================

The ABD matrix of a [0/90]s carbon/epoxy laminate (:class:`petalsim.Laminate`), the building
block of every shell in petalsim: symmetric, so no membrane-bending coupling (B = 0).
"""
import numpy as np

import petalsim as ps

ply = ps.materials.T300_5208
lam = ps.Laminate([(ply, 0.125e-3, a) for a in np.radians([0, 90, 90, 0])])
np.set_printoptions(precision=3, suppress=False)
print("A [N/m]:\n", lam.abd[:3, :3])
print("max |B| [N]:", np.abs(lam.abd[:3, 3:]).max())
print("D [N m]:\n", lam.abd[3:, 3:])
