"""Force elements: generalized forces ``Q(x, x', t)`` on a few local coordinates.

Each element returns ``Q (n_loc,)`` and, for the iteration matrix, ``K_t = -dQ/dx`` and
``C_t = -dQ/dx'`` (dense ``(n_loc, n_loc)``, exact). Torques about a revolute joint act through
the virtual work of its angle: ``Q = tau * dtheta/dx``.
"""
from __future__ import annotations

import numpy as np

from .constraints import AngleConstraint
from .rotation import E_matrix, ET_hat


class ForceElement:
    kind = "force"
    joint = None

    def __init__(self, name):
        self.name = name

    gdofs: np.ndarray

    def evaluate(self, x, xd, t, jac=False):
        raise NotImplementedError

    def potential(self, x, t=None) -> float:
        return 0.0

    def torque(self, x, xd, t) -> float:
        """Torque about the joint axis on body b [N m] (joint elements only)."""
        return 0.0

    def prepare(self):
        pass


def release_ramp(t: float, duration: float) -> float:
    """Share of a spring's torque released by time ``t`` [s] over ``duration`` [s]: the smooth
    step ``3 s^2 - 2 s^3`` of ``s = t / duration`` (1 from the start if ``duration`` is 0)."""
    if duration <= 0.0 or t >= duration:
        return 1.0
    if t <= 0.0:
        return 0.0
    x = t / duration
    return x * x * (3.0 - 2.0 * x)


class TorsionalSpringDamper(ForceElement):
    """``tau = -r(t) k (theta - theta_0) - c theta'`` on a revolute joint; optional latch.

    ``r(t)`` = :func:`release_ramp` of ``t - start_time`` over ``release_time`` (0: the spring acts
    in full from the start). With ``start_time > 0`` a release latch holds the joint at its initial
    angle until then (an :class:`AngleConstraint`, switched off at the first accepted step at or
    after ``start_time`` by :class:`~petalsim.mbs.switching.ConstraintSwitches`; the integrator
    then restarts from a consistent state).
    Why a release time: a preloaded spring let go at once is a step torque on the bracket it acts
    on, whose inertia about the hinge line (the bracket and the bonded edge of a thin shell) is
    tiny, so the step excites the shell's highest modes at the root; a release mechanism takes a
    few milliseconds, far shorter than the petal's period, and with it the response of the low
    modes is the same as to the step while the integrator can take ordinary steps.

    With ``latch=True`` the joint locks when the angle reaches the latch angle (``theta_0``
    unless given): the step that
    crosses it is retaken with the step size found by secant iteration on the crossing (event
    location, to ``LATCH_TOL``), then an :class:`AngleConstraint` at ``theta_0`` is switched on
    and the velocities are projected on it (a perfectly plastic impact; the impulse is internal,
    so linear and angular momentum are unchanged).
    """

    kind = "spring-damper"

    def __init__(self, name, joint, stiffness, damping, target_angle, latch=False, latch_angle=None,
                 release_time=0.0, start_time=0.0):
        super().__init__(name)
        self.joint = joint
        self.k, self.c, self.target = float(stiffness), float(damping), float(target_angle)
        self.release_time = float(release_time)
        self.start_time = float(start_time)
        # a preloaded spring (free angle beyond the stop) latches at the stop, not at its free angle
        self.latch_at = self.target if latch_angle is None else float(latch_angle)
        self.gdofs = joint.gdofs
        self.lock = None
        if latch:
            self.lock = AngleConstraint(f"{name}.latch", joint, lambda t, a=self.latch_at: a,
                                        rate_fn=lambda t: 0.0, accel_fn=lambda t: 0.0,
                                        active=False)
        self.hold = None
        if self.start_time > 0.0:
            a0 = float(joint.initial_angle)
            self.hold = AngleConstraint(f"{name}.release_latch", joint, lambda t, a=a0: a,
                                        rate_fn=lambda t: 0.0, accel_fn=lambda t: 0.0,
                                        active=True)
        self._side = None

    @property
    def breakpoints(self) -> tuple:
        """Times [s] where the torque is not smooth: the release and the end of its ramp."""
        if self.start_time <= 0.0 and self.release_time <= 0.0:
            return ()
        return (self.start_time, self.start_time + self.release_time)

    def prepare(self):
        self._side = None

    def _share(self, t) -> float:
        """Share of the spring's torque acting at ``t``."""
        return release_ramp(t - self.start_time, self.release_time) if t >= self.start_time else 0.0

    def releases_at(self, t) -> bool:
        """True if a held joint is let go at an accepted state at ``t`` (the start time is reached)."""
        return self.hold is not None and t >= self.start_time - 1e-12

    def evaluate(self, x, xd, t, jac=False):
        th = self.joint.angle(x, jac)
        g = th.jac[0]
        rate = g @ xd
        k = self.k * self._share(t)
        tau = -k * (th.val[0] - self.target) - self.c * rate
        Q = tau * g
        if not jac:
            return Q, None, None
        H = th.hess_or_zero()[0]
        Kt = -(tau * H - k * np.outer(g, g) - self.c * np.outer(g, H @ xd))
        Ct = self.c * np.outer(g, g)
        return Q, Kt, Ct

    def potential(self, x, t=None):
        """Spring energy [J] (of the released share at ``t``; in full if ``t`` is None)."""
        r = 1.0 if t is None else self._share(t)
        return 0.5 * r * self.k * (self.joint.angle(x).val[0] - self.target) ** 2

    def torque(self, x, xd, t):
        th = self.joint.angle(x)
        k = self.k * self._share(t)
        return -k * (th.val[0] - self.target) - self.c * (th.jac[0] @ xd)

    #: the latch engages when the angle is within this distance of the target [rad]
    LATCH_TOL = 1e-10

    def latch_reached(self, x) -> bool:
        """At an accepted state of an open latch: True if the stop is reached or was crossed
        since the last accepted state (the side of the stop is remembered for the next)."""
        if self.lock is None:
            return False
        d = self.joint.angle(x).val[0] - self.latch_at
        prev, self._side = self._side, d
        return abs(d) <= self.LATCH_TOL or (prev is not None and prev * d < 0)

    def crossing_fraction(self, x):
        """Fraction of the last step at which an open latch's angle crossed the stop (linear
        interpolation), or ``None`` if it did not cross or is already within ``LATCH_TOL``."""
        if self.lock is None or self._side is None:
            return None
        d = self.joint.angle(x).val[0] - self.latch_at
        d0 = self._side
        if d0 * d < 0 and abs(d) > self.LATCH_TOL:
            return d0 / (d0 - d)
        return None


class JointTorque(ForceElement):
    """Prescribed torque ``tau(t)`` [N m] on body b about a revolute joint (-tau on body a)."""

    kind = "joint-torque"

    def __init__(self, name, joint, torque_fn):
        super().__init__(name)
        self.joint, self.fn = joint, torque_fn
        self.gdofs = joint.gdofs

    def evaluate(self, x, xd, t, jac=False):
        th = self.joint.angle(x, jac)
        tau = float(self.fn(t))
        Q = tau * th.jac[0]
        if not jac:
            return Q, None, None
        return Q, -tau * th.hess_or_zero()[0], None

    def torque(self, x, xd, t):
        return float(self.fn(t))


class PointForce(ForceElement):
    """Force ``F(t) (3,)`` [N], global frame, at a material point of a rigid body or a shell node."""

    kind = "point-force"

    def __init__(self, name, side, locator, force_fn):
        super().__init__(name)
        self.side, self.locator, self.fn = side, locator, force_fn
        self.gdofs = side.gdofs
        side.bind(0, len(side.gdofs))

    def _point(self, x, second):
        if hasattr(self.side, "position"):
            return self.side.position(x, 0, second)
        return self.side.point(x, self.locator, second)

    def evaluate(self, x, xd, t, jac=False):
        F = np.asarray(self.fn(t), dtype=float).reshape(3)
        pt = self._point(x, jac)
        Q = pt.jac.T @ F
        if not jac:
            return Q, None, None
        Kt = None if pt.hess is None else -np.einsum("i,inm->nm", F, pt.hess)
        return Q, Kt, None


class BodyTorque(ForceElement):
    """Torque ``n(t) (3,)`` [N m], global frame, on a rigid body (``-n`` on ``reaction``)."""

    kind = "torque"

    def __init__(self, name, body, torque_fn, reaction=None):
        super().__init__(name)
        self.fn = torque_fn
        self.bodies = [body] + ([reaction] if reaction is not None and reaction.kind == "rigid" else [])
        self.signs = [1.0, -1.0][:len(self.bodies)]
        self.gdofs = np.concatenate([b.dofs() for b in self.bodies]).astype(np.int64)

    def evaluate(self, x, xd, t, jac=False):
        n = np.asarray(self.fn(t), dtype=float).reshape(3)
        Q = np.zeros(len(self.gdofs))
        Kt = np.zeros((len(self.gdofs),) * 2) if jac else None
        for i, sgn in enumerate(self.signs):
            o = 7 * i
            p = x[o + 3:o + 7]
            Q[o + 3:o + 7] = 2.0 * sgn * E_matrix(p).T @ n
            if jac:
                Kt[o + 3:o + 7, o + 3:o + 7] = -2.0 * sgn * ET_hat(n)
        return Q, Kt, None
