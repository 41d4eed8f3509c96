"""Numba kernel of the rigid bodies' share of the residual (:meth:`petalsim.mbs.bodies.RigidGroup.
add_residual`): the einsum expressions of :meth:`~petalsim.mbs.bodies.RigidGroup.inertial_force`
body by body in one compiled loop (NumPy's eight small einsums and products cost ~60 us a
residual on the telescope's 25 brackets and hub, as much as the arithmetic of 100 shell elements)."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, nogil=True)
def rigid_residual(q, v, a, ir, ip, mass, J, TG, g, r):  # pragma: no cover - compiled
    """``r[idx] = M(q) a + 2 G^T (w' x J' w') - f_g`` of every body (``RigidGroup.inertial_force``
    minus the weight ``m g`` on the translations)."""
    G = np.empty((3, 4))
    wb = np.empty(3)
    Jw = np.empty(3)
    Ga = np.empty(3)
    y = np.empty(3)
    for b in range(mass.size):
        for i in range(3):
            for k in range(4):
                s = 0.0
                for j in range(4):
                    s += q[ip[b, j]] * TG[j, i, k]
                G[i, k] = s
        for i in range(3):
            s = 0.0
            t = 0.0
            for k in range(4):
                s += G[i, k] * v[ip[b, k]]
                t += G[i, k] * a[ip[b, k]]
            wb[i] = 2.0 * s
            Ga[i] = t
        for i in range(3):
            s = 0.0
            t = 0.0
            for k in range(3):
                s += J[b, i, k] * wb[k]
                t += J[b, i, k] * Ga[k]
            Jw[i] = s
            y[i] = 4.0 * t
        y[0] += 2.0 * (wb[1] * Jw[2] - wb[2] * Jw[1])
        y[1] += 2.0 * (wb[2] * Jw[0] - wb[0] * Jw[2])
        y[2] += 2.0 * (wb[0] * Jw[1] - wb[1] * Jw[0])
        for i in range(3):
            r[ir[b, i]] = mass[b] * (a[ir[b, i]] - g[i])
        for k in range(4):
            s = 0.0
            for i in range(3):
                s += G[i, k] * y[i]
            r[ip[b, k]] = s
