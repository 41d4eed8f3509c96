"""Independent reference for one F-DST petal turning as a rigid body about its hinge.

Mass and moment of inertia about the hinge axis by direct quadrature over the exact petal
region (plan view: between octagon edge 0, the rim circle and the two radial lines at
+-22.5 deg; lifted on z = r^2 / (4 f), area element sqrt(1 + r^2 / (4 f^2)) dx dy), without the
finite-element mesh. The hinge axis is the horizontal line along octagon edge 0 at the height
of the hinge points. Then the rigid-body ODE of the elastic hinge,
``I theta'' + c theta' + K (theta - theta_free) = 0`` for the angle still to go, is integrated
with scipy's solve_ivp at tight tolerances.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp


def petal_inertia(focal_length=1.0, aperture_radius=0.5, circum_radius=0.175, areal_density=3.3,
                  hinge_radius=None, n=800):
    """``(mass [kg], inertia about the hinge axis [kg m^2])`` of petal A1 (centred on +x).

    ``hinge_radius``: plan-view radius of the hinge points (default: their value for hinge points
    at 1/4 and 3/4 of the edge, where the plan distance from the center is
    ``sqrt(x_e^2 + (L/4)^2)``, ``x_e`` the edge apothem, L the edge length).
    """
    f, a, rc = focal_length, aperture_radius, circum_radius
    xe = rc * np.cos(np.pi / 8)                     # apothem: edge 0 is the line x = xe
    half = rc * np.sin(np.pi / 8)                   # half edge length
    if hinge_radius is None:
        hinge_radius = np.hypot(xe, half / 2)
    z_h = hinge_radius ** 2 / (4 * f)
    # polar quadrature over phi in [-22.5, 22.5] deg, r from the edge (xe / cos phi) to a
    phi_x, phi_w = np.polynomial.legendre.leggauss(n)
    t_x, t_w = np.polynomial.legendre.leggauss(n)
    pmax = np.pi / 8
    phi = pmax * phi_x
    wphi = pmax * phi_w
    r0 = xe / np.cos(phi)
    r = r0[:, None] + (a - r0[:, None]) * 0.5 * (t_x[None, :] + 1)
    wr = 0.5 * (a - r0)[:, None] * t_w[None, :]
    dA = wphi[:, None] * wr * r * np.sqrt(1 + r ** 2 / (4 * f ** 2))
    x = r * np.cos(phi[:, None])
    z = r ** 2 / (4 * f)
    d2 = (x - xe) ** 2 + (z - z_h) ** 2             # distance from the line x = xe, z = z_h along y
    return float(areal_density * dA.sum()), float(areal_density * (dA * d2).sum())


def elastic_hinge_history(inertia, stiffness, damping, theta0, t, theta_free=0.0, release_time=0.0):
    """Hinge angle still to go ``theta(t)`` [rad] of a rigid petal under the elastic hinge:
    ``I theta'' = -r(t) K (theta - theta_free) - c theta'``, released at rest at ``theta0``, the
    spring's share ``r(t)`` rising as ``3 s^2 - 2 s^3``, ``s = t / release_time`` (1 if 0)."""
    def ramp(tt):
        if release_time <= 0.0 or tt >= release_time:
            return 1.0
        x = max(tt, 0.0) / release_time
        return x * x * (3.0 - 2.0 * x)

    def rhs(tt, y):
        return [y[1], (-ramp(tt) * stiffness * (y[0] - theta_free) - damping * y[1]) / inertia]
    sol = solve_ivp(rhs, (t[0], t[-1]), [theta0, 0.0], t_eval=t, rtol=1e-11, atol=1e-13, method="DOP853",
                    max_step=release_time / 20 if release_time > 0 else np.inf)
    return sol.y[0], sol.y[1]
