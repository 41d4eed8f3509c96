"""Hand estimates beside the simulation: what decides a petal's deformation during deployment.

A petal on its hinge bracket is loaded, in the bracket's frame, by its own inertia: a hinge
angular acceleration ``alpha`` accelerates each point by ``alpha e x (x - p)`` (``e`` the hinge
axis through ``p``), and with the ANCF's constant mass matrix the consistent load of that rigid
field is exactly ``f = -alpha M a1`` (``a1`` the nodal coordinates' acceleration per unit
``alpha``: positions ``e x (r - p)``, slopes ``e x r_,u``). Three estimates follow from it:

* quasi-static: the petal clamped on its bracket under ``f`` gives the Q0 deformation per unit
  hinge acceleration, ``q0_per_alpha`` [m per rad/s^2]; times the drive's peak acceleration it is
  the deformation of a load slow against the petal's first period (the servo);
* rigid petal: ``J theta'' = r(t) K (theta_free - theta) - c theta'`` (the elastic hinge of
  :class:`petalsim.mbs.forces.TorsionalSpringDamper`, ``J`` the petal's inertia about its hinge):
  the peak opening rate, the time to the latch, and the hinge's torque history;
* one elastic mode on the hinge: the rigid rotation ``theta`` and the first fixed-interface mode
  ``eta`` of the petal clamped on its bracket (the hybrid coordinate method with one mode,
  Craig & Bampton 1968), ``[J L; L 1] [theta''; eta''] + [c theta'; w1^2 eta] = [tau; 0]``,
  ``L = phi1^T M a1``: the start torque's load against the petal's first frequency, with the
  damper that takes most of the torque after ``J / c`` (9 ms for the F-DST petal: the start is an
  impulse on a 160 ms period, not a step).

Workflow::

    from petalsim.fdst.estimates import petal_on_bracket, rigid_hinge, hinge_with_mode
    p = petal_on_bracket(scenario)                 # mass, J, f1, q0_per_alpha, mode participation
    r = rigid_hinge(scenario, p)                   # peak rate [rad/s] and when, time to the latch
    m = hinge_with_mode(scenario, p)               # peak Q0 [m] of the one-mode model
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from ..elements.kirchhoff import KirchhoffShell
from ..mbs.forces import release_ramp
from ..shell_model import ShellModel
from .model import build_geometry, build_laminate, shell_options
from .names import PETALS
from .scenario import Scenario, servo_motion

__all__ = ["PetalOnBracket", "petal_on_bracket", "rigid_hinge", "RigidHinge", "hinge_with_mode",
           "preload_for_peak_rate", "damping_for_peak_rate", "frequency_for_peak_q0",
           "servo_peak_accel"]


@dataclass(frozen=True)
class PetalOnBracket:
    """A petal clamped on its hinge bracket's nodes, in its deployed position.

    ``mass`` [kg]; ``inertia`` about the hinge axis [kg m^2] (the shell; the bracket's is negligible);
    ``frequency`` f1 [Hz] and ``omega1`` [rad/s] of the first clamped mode; ``q0_per_alpha``
    [m s^2/rad]: the static Q0 deformation along the optical axis per unit hinge acceleration;
    ``participation`` L = phi1^T M a1 [kg^0.5 m] and ``phi_q0`` [kg^-0.5] (the mass-normalized
    mode's Q0 value) of the one-mode model."""
    mass: float
    inertia: float
    frequency: float
    q0_per_alpha: float
    participation: float
    phi_q0: float

    @property
    def omega1(self) -> float:
        return 2.0 * math.pi * self.frequency


def petal_on_bracket(sc: Scenario, petal: str = "A1") -> PetalOnBracket:
    """The quantities of :class:`PetalOnBracket` for ``petal`` of ``sc`` (its mesh and laminate)."""
    k = PETALS.index(petal)
    geo = build_geometry(sc)
    el = KirchhoffShell(geo.petal_mesh(k), build_laminate(sc), **shell_options(sc))
    model = ShellModel.from_element(el)
    model.clamp(geo.hinge_edge_nodes(k)[1])
    p0, p1 = geo.hinge_points(k)
    axis = (p1 - p0) / np.linalg.norm(p1 - p0)
    q = el.q_ref.reshape(-1, 3, 3)                          # node, (r, r_u, r_v), xyz
    a1 = np.empty_like(q)
    a1[:, 0] = np.cross(axis, q[:, 0] - p0)
    a1[:, 1:] = np.cross(axis, q[:, 1:])
    a1 = a1.ravel()
    M = el.mass_matrix
    model.add_load_vector(-(M @ a1))
    rim = int(el.mesh.node_sets["rim_mid"][0])
    zdof = 9 * rim + 2                                      # Q0's z: the deployed optical axis
    q0_per_alpha = float(model.solve_linear()[zdof] - el.q_ref[zdof])
    freqs, shapes = model.modes(1)
    phi = shapes[0]
    return PetalOnBracket(mass=el.mass, inertia=float(a1 @ (M @ a1)),
                          frequency=float(freqs[0]), q0_per_alpha=q0_per_alpha,
                          participation=float(phi @ (M @ a1)), phi_q0=float(phi[zdof]))


def _spring(sc: Scenario, theta, rate, t, theta0):
    e = sc.elastic
    tau = release_ramp(t, e.release_time) * e.stiffness * (theta0 + e.free_angle_offset - theta)
    return tau - e.damping * rate


@dataclass(frozen=True)
class RigidHinge:
    """The rigid petal on its elastic hinge: ``time`` [s], ``angle``, ``rate`` (opening) [rad,
    rad/s], ``peak_rate`` [rad/s] at ``peak_time`` [s], ``latch_time`` [s] (NaN: not reached),
    ``peak_accel`` [rad/s^2]."""
    time: np.ndarray
    angle: np.ndarray
    rate: np.ndarray
    peak_rate: float
    peak_time: float
    latch_time: float
    peak_accel: float


def rigid_hinge(sc: Scenario, petal: PetalOnBracket, fold_angle: float | None = None,
                t_end: float = 10.0) -> RigidHinge:
    """Integrate the rigid petal on the scenario's elastic hinge from rest, folded, to the latch
    (or ``t_end``)."""
    th0 = sc.petals.A1.fold_angle if fold_angle is None else fold_angle
    J = petal.inertia

    def f(t, y):
        return [y[1], _spring(sc, y[0], y[1], t, th0) / J]

    def latch(t, y):
        return y[0] - th0
    latch.terminal, latch.direction = True, 1
    sol = solve_ivp(f, (0.0, t_end), [0.0, 0.0], method="LSODA", events=latch, rtol=1e-9, atol=1e-12,
                    max_step=1e-3, dense_output=False)
    t, th, w = sol.t, sol.y[0], sol.y[1]
    acc = np.array([f(ti, [a, b])[1] for ti, a, b in zip(t, th, w)])
    i = int(np.argmax(w))
    lt = float(sol.t_events[0][0]) if len(sol.t_events[0]) else math.nan
    return RigidHinge(t, th, w, float(w[i]), float(t[i]), lt, float(np.max(np.abs(acc))))


def hinge_with_mode(sc: Scenario, petal: PetalOnBracket, t_end: float = 0.5,
                    frequency: float | None = None) -> dict:
    """The one-mode model (see module doc) from rest over ``t_end`` [s]: ``time`` [s], ``q0``
    [m] (Q0 deformation), ``rate`` [rad/s]; ``peak_q0`` [m] (largest magnitude) at
    ``peak_time`` [s]. ``frequency`` [Hz] replaces the petal's f1 (the modal participation kept:
    a stiffer petal of the same mass)."""
    th0 = sc.petals.A1.fold_angle
    J, L = petal.inertia, petal.participation
    w1 = petal.omega1 if frequency is None else 2.0 * math.pi * frequency
    Minv = np.linalg.inv(np.array([[J, L], [L, 1.0]]))

    e = sc.elastic

    def augmented(t):
        """d/dt [y; 1] = G(t) [y; 1]: the model is linear, time-dependent only by the ramp."""
        r = release_ramp(t, e.release_time)
        d = Minv @ np.array([[-r * e.stiffness, 0.0, -e.damping, 0.0, r * e.stiffness * (th0 + e.free_angle_offset)],
                             [0.0, -w1 * w1, 0.0, 0.0, 0.0]])
        return np.vstack([[0.0, 0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, 0.0], d, np.zeros(5)])
    # exact (matrix exponential) steps, the ramp taken at each step's midpoint: the system is
    # stiff (J - L^2 << J) and an explicit or implicit integrator would crawl
    dt = min(1e-4, 2.0 * math.pi / w1 / 200.0)
    n = int(math.ceil(t_end / dt))
    t = np.arange(n + 1) * dt
    Y = np.zeros((n + 1, 5))
    Y[0, 4] = 1.0
    steady = expm(augmented(t_end) * dt)
    for k in range(n):
        mid = t[k] + 0.5 * dt
        E = expm(augmented(mid) * dt) if mid < e.release_time else steady
        Y[k + 1] = E @ Y[k]
    sol_t, eta, rate = t, Y[:, 1], Y[:, 2]
    q0 = petal.phi_q0 * eta
    i = int(np.argmax(np.abs(q0)))
    return {"time": sol_t, "q0": q0, "rate": rate, "peak_q0": float(abs(q0[i])),
            "peak_time": float(sol_t[i])}


def servo_peak_accel(sc: Scenario, fold_angle: float | None = None) -> float:
    """Largest hinge acceleration [rad/s^2] of the scenario's servo law over its duration."""
    th0 = sc.petals.A1.fold_angle if fold_angle is None else fold_angle
    t = np.linspace(0.0, sc.servo.duration, 2001)
    return float(max(abs(servo_motion(sc.servo, th0, ti)[2]) for ti in t))


def _root(f, lo: float, hi: float) -> float:
    """Root of ``f`` on ``[lo, hi]`` (NaN when it does not change sign there)."""
    from scipy.optimize import brentq
    a, b = f(lo), f(hi)
    if not (np.isfinite(a) and np.isfinite(b)) or a * b > 0:
        return math.nan
    return float(brentq(f, lo, hi, xtol=1e-10 * max(1.0, abs(hi)), rtol=1e-8))


def preload_for_peak_rate(sc: Scenario, petal: PetalOnBracket, rate: float) -> float:
    """The spring's free-angle offset beyond the deployed angle [rad] (``elastic.free_angle_offset``,
    the other hinge parameters kept) at which the rigid petal's peak opening rate is ``rate``
    [rad/s]; NaN if none up to 180 deg."""
    def f(off):
        s = sc.updated({"elastic": {"free_angle_offset": math.degrees(off)}})
        return rigid_hinge(s, petal, t_end=2.0).peak_rate - rate
    return _root(f, 0.0, math.radians(179.0))


def damping_for_peak_rate(sc: Scenario, petal: PetalOnBracket, rate: float) -> float:
    """The hinge damping [N m s/rad] (stiffness and free angle kept) at which the rigid petal's
    peak opening rate is ``rate`` [rad/s]; NaN if no damping down to 1% of the scenario's gives it."""
    c0 = sc.elastic.damping

    def f(c):
        s = sc.updated({"elastic": {"damping": f"{c} N m s/rad"}})
        return rigid_hinge(s, petal, t_end=4.0).peak_rate - rate
    return _root(f, 0.01 * c0, c0)


def frequency_for_peak_q0(sc: Scenario, petal: PetalOnBracket, q0: float) -> float:
    """The first frequency [Hz] a petal of the same mass distribution would need for the one-mode
    model's peak Q0 to be ``q0`` [m] under the scenario's elastic hinge (over its first 80 ms,
    where the peak falls); NaN outside f1..2 kHz."""
    def f(logf):
        fr = math.exp(logf)
        r = hinge_with_mode(sc, petal, t_end=0.08, frequency=fr)
        return math.log(r["peak_q0"] / q0)
    return math.exp(_root(f, math.log(petal.frequency), math.log(2e3)))
