"""Numba kernel of the rigid bodies' share of the residual (:meth:`petalsim.mbs.bodies.RigidGroup.
add_residual`): the einsum expressions of :meth:`~petalsim.mbs.bodies.RigidGroup.inertial_force`
body by body in one compiled loop (NumPy's eight small einsums and products on a few dozen
bodies are dominated by call overhead)."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, nogil=True)
def _g_matrix(q, ip, b, TG, G):  # pragma: no cover - compiled
    """``G (3, 4) = G(p)`` of body ``b`` (``sum_j p_j TG[j]``, :func:`petalsim.mbs.rotation.G_matrix`)."""
    for i in range(3):
        for k in range(4):
            s = 0.0
            for j in range(4):
                s += q[ip[b, j]] * TG[j, i, k]
            G[i, k] = s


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
        _g_matrix(q, ip, b, TG, G)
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


@njit(cache=True, fastmath=False, nogil=True)
def rigid_mechanics(q, v, ir, ip, mass, J, TG, TA16, g, out):  # pragma: no cover - compiled
    """The rigid bodies' kinetic energy, gravity potential, linear and angular momentum (about the
    origin) and first mass moment summed over the bodies, into ``out (11,)``: ``T, V_g, P (3),
    L (3), sum m r (3)`` (:meth:`RigidGroup.kinetic_energy` and :meth:`RigidGroup.momenta` in
    one loop; ``V_g = -sum m g.r``)."""
    for k in range(out.size):
        out[k] = 0.0
    G = np.empty((3, 4))
    wb = np.empty(3)
    Jw = np.empty(3)
    A = np.empty((3, 3))
    for b in range(mass.size):
        m = mass[b]
        _g_matrix(q, ip, b, TG, G)
        for i in range(3):
            s = 0.0
            for k in range(4):
                s += G[i, k] * v[ip[b, k]]
            wb[i] = 2.0 * s
        for i in range(3):
            s = 0.0
            for k in range(3):
                s += J[b, i, k] * wb[k]
            Jw[i] = s
        for c in range(9):
            s = 0.0
            for j in range(4):
                for k in range(4):
                    s += q[ip[b, j]] * q[ip[b, k]] * TA16[4 * j + k, c]
            A[c // 3, c % 3] = s
        rd0, rd1, rd2 = v[ir[b, 0]], v[ir[b, 1]], v[ir[b, 2]]
        r0, r1, r2 = q[ir[b, 0]], q[ir[b, 1]], q[ir[b, 2]]
        out[0] += 0.5 * m * (rd0 * rd0 + rd1 * rd1 + rd2 * rd2) + 0.5 * (wb[0] * Jw[0] + wb[1] * Jw[1] + wb[2] * Jw[2])
        out[1] -= m * (g[0] * r0 + g[1] * r1 + g[2] * r2)
        P0, P1, P2 = m * rd0, m * rd1, m * rd2
        out[2] += P0
        out[3] += P1
        out[4] += P2
        out[5] += r1 * P2 - r2 * P1
        out[6] += r2 * P0 - r0 * P2
        out[7] += r0 * P1 - r1 * P0
        for i in range(3):
            out[5 + i] += A[i, 0] * Jw[0] + A[i, 1] * Jw[1] + A[i, 2] * Jw[2]
        out[8] += m * r0
        out[9] += m * r1
        out[10] += m * r2
