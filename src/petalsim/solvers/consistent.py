"""Consistent states on the constraints: the start of a run (or a restart after a constraint
switch) and the velocity projection after a step.

Start: positions and velocities are projected on the constraints (minimum mass-weighted change)
and the accelerations and multipliers come from one solve of the augmented system
``[M Phi_q^T; Phi_q 0] [q''; lambda] = [Q; gamma]``; given the step ``h``, the scheme's ``a_0``
is ``q''`` at ``t + (alpha_m - alpha_f) h`` (Arnold and Bruls 2007), which leaves no ``O(h)``
transient in the accelerations and multipliers.

Projection (with ``rho_inf = 1``, or ``NewtonOptions.projection``): the index-3 scheme without
numerical dissipation is unstable on constrained systems (Cardona and Geradin 1989): the
velocity error normal to the constraints alternates in sign from step to step and drives a
linearly growing acceleration and multiplier error. The velocities are therefore projected after
every step on the hidden constraint ``Phi_q v + Phi_t = 0`` with the mass metric, as in the
index-3 augmented Lagrangian formulation with projections (Bayo and Ledesma 1996; Cuadrado,
Cardenal and Bayo 1997). The correction is a constraint impulse (``M dv = -Phi_q^T mu``): the
kinetic energy can only decrease, and linear and angular momentum are unchanged (translation-
and rotation-invariant constraints). The accelerations are not projected: changing ``a`` inside
the Newmark recursion dissipates energy secularly.
"""
from __future__ import annotations

import numpy as np

from .factor_check import SingularMatrixError
from .linalg import factorize
from .newton import Newton, StepFailure
from .record import State
from .status import Status

#: position projections at the start before giving up
MAX_PROJECTIONS = 30


class ConstraintProjection:
    """The consistent start and the velocity projection of one run, with factors of their own
    (mass matrices with the constraint rows share a pattern, so PARDISO's symbolic analysis is
    made once for them all; the Newton matrix's factors are kept apart, as the analysis fixes
    the matching and scaling from the values it sees)."""

    def __init__(self, newton: Newton):
        self.newton = newton
        self.p = newton.p
        self._factors = None

    def _mass_factors(self, t, q, v):
        """Factors of ``[M, s Phi_q^T; s Phi_q, 0]`` at ``q``, and the matrix."""
        nw = self.newton
        A = self.p.iteration_matrix(t, q, v, np.zeros(nw.n), np.zeros(nw.m), 1.0, 0.0, 0.0, nw.s)
        self._factors = factorize(A, nw.linear_solver, self._factors, nw.reuse.counted)
        return self._factors, A

    def _solve(self, factors, top, bottom, inactive):
        """``factors^-1 [top; bottom]`` with the switched-off rows' entries zero."""
        rhs = np.concatenate([top, bottom])
        rhs[self.newton.n:][inactive] = 0.0
        return factors.solve(rhs)

    def initialize(self, t, q, v, h=None) -> State:
        """Project ``q, v`` on the constraints and solve for consistent ``q''``, ``lambda``
        (and, given the step ``h``, the starting value of ``a``)."""
        nw = self.newton
        n, m, s = nw.n, nw.m, nw.s
        q, v = q.copy(), v.copy()
        zero_n, zero_m = np.zeros(n), np.zeros(m)
        inactive = self.p.inactive_rows()
        try:
            for _ in range(MAX_PROJECTIONS):
                _, phi = nw.residual(t, q, v, zero_n, zero_m)
                if nw.phi_error(phi, inactive) <= 1.0:
                    break
                A, _ = self._mass_factors(t, q, v)
                q += self._solve(A, zero_n, -s * phi, inactive)[:n]
            else:
                raise StepFailure("position projection did not converge", Status.INITIALIZATION_FAILED)
            A, _ = self._mass_factors(t, q, v)
            v += self._solve(A, zero_n, -s * self.p.constraint_rates(t, q, v), inactive)[:n]
            r0, _ = nw.residual(t, q, v, zero_n, zero_m)
            x = self._solve(A, -r0, s * self.p.constraint_gamma(t, q, v), inactive)
        except SingularMatrixError as exc:
            raise StepFailure(f"singular augmented mass matrix at t = {t:g} ({exc})", Status.SINGULAR)
        acc = x[:n]
        lam = s * x[n:]
        if not (np.all(np.isfinite(acc)) and np.all(np.isfinite(lam))):
            raise StepFailure("initial accelerations are not finite", Status.SINGULAR)
        nw.invalidate()
        a0 = acc.copy() if h is None else self._shifted_start(t, q, v, acc, h, inactive)
        return State(t, q, v, acc, a0, lam)

    def _shifted_start(self, t, q, v, acc, h, inactive):
        """The scheme's ``a_0``: ``q''`` at ``t + (alpha_m - alpha_f) h`` (from a Taylor step
        there), or ``q''(t)`` when that solve fails."""
        d = self.newton.scheme.start_shift(h)
        if d == 0.0:
            return acc.copy()
        nw = self.newton
        q1, v1 = q + d * v + 0.5 * d * d * acc, v + d * acc
        try:
            r1, _ = nw.residual(t + d, q1, v1, np.zeros(nw.n), np.zeros(nw.m))
            A1, _ = self._mass_factors(t + d, q1, v1)
            a1 = self._solve(A1, -r1, nw.s * self.p.constraint_gamma(t + d, q1, v1), inactive)[:nw.n]
        except (SingularMatrixError, StepFailure):
            return acc.copy()
        return a1 if np.all(np.isfinite(a1)) else acc.copy()

    def project(self, st: State) -> State:
        """Mass-orthogonal projection of ``v`` on ``Phi_q v + Phi_t = 0`` (the hidden velocity
        constraint), keeping ``q``, ``q''``, ``a`` and the multipliers (module docstring)."""
        nw = self.newton
        if nw.m == 0:
            return st
        inactive = self.p.inactive_rows()
        P, A = self._mass_factors(st.t, st.q, st.v)
        nw.stats["n_projections"] += 1
        B = A[nw.n:, :nw.n]                                   # s Phi_q
        res = B @ st.v / nw.s + self.p.constraint_phi_t(st.t)
        res[inactive] = 0.0
        v = st.v + P.solve(np.concatenate([np.zeros(nw.n), -nw.s * res]))[:nw.n]
        return State(st.t, st.q, v, st.acc, st.a, st.lam, st.prev)
