"""Index-3 generalized-alpha integrator for constrained mechanical systems.

Solves ``M(q) q'' + Phi_q^T lambda = Q(q, q', t)``, ``Phi(q, t) = 0`` with the scheme of
Arnold and Bruls (2007, Multibody Syst Dyn 18:185-202), with the Chung-Hulbert parameters
of the spectral radius ``rho_inf`` at infinite frequency::

    alpha_m = (2 rho - 1) / (rho + 1),  alpha_f = rho / (rho + 1),
    gamma = 1/2 + alpha_f - alpha_m,     beta = (gamma + 1/2)^2 / 4
    q_{n+1} = q_n + h v_n + h^2 (1/2 - beta) a_n + h^2 beta a_{n+1}
    v_{n+1} = v_n + h (1 - gamma) a_n + h gamma a_{n+1}
    (1 - alpha_m) a_{n+1} + alpha_m a_n = (1 - alpha_f) q''_{n+1} + alpha_f q''_n

with the equations of motion and the position constraints enforced at ``t_{n+1}``.

Newton iteration (on ``dq``, with ``dv = gamma' dq``, ``dq'' = beta' dq``)::

    [ c S_t      s Phi_q^T ] [ dq  ]   [ -c r   ]     c = 1 / beta' = h^2 beta (1 - alpha_f) / (1 - alpha_m)
    [ s Phi_q    0         ] [ dmu ] = [ -s Phi ]     lambda = (s / c) mu

i.e. the equation rows are multiplied by ``c`` and the constraint rows and multipliers by the
mass scale ``s`` of the problem: the scaling of Bottasso, Bauchau and Cardona (2007,
"Time-step-size-independent conditioning and sensitivity to perturbations in the numerical
solution of index three differential algebraic equations"), which keeps the condition number
bounded as ``h -> 0`` instead of growing like ``h^-4``. ``c S_t = M + c gamma' C_t + c K_t``.

Newton: the LU factors are reused across iterations and steps (modified Newton), with a
cost model from running timings of a factorization and of an iteration. The next step
refactorizes when the observed contraction rate exceeded ``NewtonOptions.refactor_rate``
(0.5 when a factorization costs more than ten iterations, 0.8 beyond forty) or when the
iterations a fresh Jacobian would save cost more than a factorization; an attempt with old
factors may take as many iterations as a factorization costs (up to ``4 max_iter``). A failing
attempt with old factors is retried with fresh ones (and, when the failed attempt cost more
than a factorization, the next 1, 3, 7, ... 63 steps start fresh, e.g. for a small stiff shell
in fast rotation), and a failure with fresh ones halves the step (up to ``max_step_cuts``
times; the step grows back after four converged sub-steps), as in scipy's ``radau.py``. The
predictor extrapolates ``q''`` and ``lambda`` linearly from the last two steps.

Co-rotated factors (``NewtonOptions.corotate``, on by default): an ANCF shell's coordinates are
all global vectors (positions and slopes) and its internal forces are objective, so a rigid
rotation ``R`` of the shell turns its block of the iteration matrix into ``T S_t T^T``,
``T = I (x) R`` (its mass matrix is invariant). With old factors, each shell's rotation since the
factorization (least-squares fit of its nodes) is therefore applied to the solve,
``dx = Q S_old^-1 Q^T rhs`` with ``Q`` the shells' ``T`` (identity on the other coordinates and
the multipliers). Without it a rotating thin shell's old matrix puts membrane stiffness into
bending directions: in the telescope's deployment the factors failed within a step (contraction
rates 0.6-1.8); with it the constraint couplings carry the only mismatch, of the order of the
rotation since the factorization. A common translation of all bodies would then no longer be
corrected exactly by each increment (a free-floating plate's linear momentum drifted by 3e-11 to
1.4e-9 of its own); for a free-floating model (its residual and constraints invariant under a
translation, checked once per run) each co-rotated increment is therefore given the common
translation that makes its summed translational rows exact, ``t^T M dq = -c t^T r``, and the
linear momentum is conserved to round-off as with plain factors.
Co-rotated factors stay usable for many steps, so their excess iterations (beyond a fresh
Jacobian's 2 per step) are summed from the factorization on, and the factors renewed once the
sum costs more than a factorization.

Convergence test (force residuals are not used: for ANCF shells they stall at ~1e-6 relative
from round-off in the membrane forces while the increments still converge):

- coordinates: increment weighted by ``tol * max(scale_i, |q_i|)`` (``scale_i`` the model
  length for position coordinates, 1 for dimensionless ones: ANCF gradients, Euler
  parameters), max norm, with the contraction estimate ``rate / (1 - rate) * ||dq||_w <= 1``;
- multipliers: increment relative to ``lam_rtol`` times the largest multiplier so far, with
  their own contraction estimate (their effect on ``q`` within a step is scaled by h^2, so the
  coordinate test alone leaves them, and the reported reactions, loose); floor
  ``1e-3 tol L s / c`` (``F = tol L s / c`` moves ``q`` by ``tol`` in one step), relaxed to
  ``F`` once the increments stop contracting (round-off), or to ten times the problem's
  ``force_noise`` (the round-off level of its force residual, if it declares one: at the start
  of a deployment the multipliers are ~1e-5 N while the ANCF membrane forces carry ~1e-8 N of
  round-off, so a purely relative test would chase noise and cut the step), or accepted once
  they stop contracting while the coordinate increments are below 1e-3 of their tolerance;
- constraints: every residual below ``phi_tol`` in its own scale, checked on the updated
  coordinates (a constraint-only evaluation, no forces).

ANCF shell slopes are weighted at ``L / l`` instead of 1 (``l`` the size of the largest element
at the node: a slope increment ``ds`` moves the element's points by ~``0.15 l ds``), so they are
held to their positions' accuracy (``petalsim.mbs.assembly.Assembly._newton_scale``). In an
error-controlled run ``tol`` and ``phi_tol`` are no tighter than
``StepControl.newton_fraction`` (1e-2) times the step tolerance: the all-petals deployment at a
step tolerance of 1e-6 converged each step to 1e-10 while allowing 1e-6 of local error; at 1e-9
it takes 918 Newton iterations and 32 factorizations instead of 1108 and 45, and at 1e-8 3% fewer
again (the elastic-hinge deployment 8% fewer), the response the same to 1e-4 of its peak.

rho_inf = 1: the index-3 scheme without numerical dissipation is unstable on constrained
systems (Cardona and Geradin 1989): the velocity error normal to the constraints alternates in
sign from step to step and drives a linearly growing acceleration/multiplier error, which
leaks into the motion (a rigid pendulum blows up within seconds). With ``rho_inf = 1`` the
velocities are therefore projected after every step on the hidden constraint
``Phi_q v + Phi_t = 0`` with the mass metric, as in the index-3 augmented Lagrangian
formulation with projections (Bayo and Ledesma 1996; Cuadrado, Cardenal and Bayo 1997); the
projection is a constraint impulse (momentum unchanged) and costs one extra factorization per
step (``NewtonOptions.projection`` forces it on or off).

Consistent initial conditions: positions and velocities are projected on the constraints
(minimum mass-weighted change) and the accelerations and multipliers come from one solve of
the augmented system ``[M Phi_q^T; Phi_q 0] [q''; lambda] = [Q; gamma]``.

Length: the step, the Newton loop with its reuse and cut rules, and this description (about 540
lines); the settings and records live in :mod:`petalsim.solvers.options` and
:mod:`petalsim.solvers.record`.
"""
from __future__ import annotations

import dataclasses
import logging
import math
import time

import numpy as np

from ..errors import ConvergenceError
from ._newton_numba import rotate_blocks, weighted_max
from .linalg import NEWTON_SKEW_TOL, SingularMatrixError, factorize, resolve_linear_solver
from .options import GeneralizedAlpha, NewtonOptions, StepControl, check_run_arguments
from .record import IntegrationRecord, Problem, State, StepInfo, _Buffers
from .status import Status

log = logging.getLogger(__name__)


class _Stopped(Exception):
    def __init__(self, message: str, state):
        super().__init__(message)
        self.message = message
        self.state = state


class _StepFailure(Exception):
    def __init__(self, reason: str, status: Status = Status.NEWTON_FAILED):
        super().__init__(reason)
        self.reason = reason
        self.status = status


class Integrator:
    """Index-3 generalized-alpha with Newton, LU reuse and step cuts; fixed steps, or with
    ``control`` (:class:`StepControl`) error-controlled ones."""

    def __init__(self, problem: Problem, scheme: GeneralizedAlpha, newton: NewtonOptions,
                 control: StepControl | None = None):
        self.p = problem
        self.control = control
        self.scheme = scheme
        self.newton = newton
        self.n, self.m = problem.n, problem.m
        self.scale = np.asarray(problem.coordinate_scale, dtype=float)
        # Newton's increment weights (an ANCF shell's slopes at their positions' accuracy, see
        # petalsim.mbs.assembly.Assembly._newton_scale); the step error keeps coordinate_scale
        self.newton_scale = np.ascontiguousarray(np.broadcast_to(
            np.asarray(getattr(problem, "newton_scale", self.scale), dtype=float), (self.n,)))
        # Newton's tolerances; an error-controlled run's no tighter than a fraction of its error
        # tolerance (StepControl.newton_fraction)
        floor = control.newton_fraction * control.tol if control is not None else 0.0
        self.tol = max(newton.tol, floor)
        self.phi_w = max(newton.phi_tol, floor) * np.asarray(problem.constraint_scale, dtype=float)
        self.s = float(problem.mass_scale)
        self._L = float(np.max(self.scale)) if self.n else 1.0
        self.linear_solver = resolve_linear_solver(newton.linear_solver)
        # counted work makes the reuse decisions reproducible; the solves are then made so too
        self._reproducible = newton.factorization_cost is not None
        self._lu = None
        self._spare = None         # factors of the initial conditions and projections
        self._lu_key = None
        self._corot_ref = None
        self._translations = False    # not checked yet (see _translation_symmetry)
        self._excess_iterations = 0
        self._need_refactor = True
        proj = newton.projection
        self.projection = (scheme.rho_inf == 1.0) if proj is None else bool(proj)
        self._on_output = None
        self._keep = True

        self._debug = log.isEnabledFor(logging.DEBUG)
        self._lam_max = 0.0      # largest multiplier seen (scale of the multiplier test)
        # multiplier noise floor: round-off of the force residual (stress-free ANCF shells leave
        # ~1e-8 N), which the multipliers of the constraints on them inherit
        self._lam_noise = 10.0 * float(getattr(problem, "force_noise", 0.0))
        self._exact_next = False     # the next factorization of the matrix itself (see _fresh)
        self._approximate = False    # the last factorization was of the symmetric part
        self._fresh_steps = 0    # steps still to start with a fresh Jacobian
        self._fresh_backoff = 0
        self._t_fact = 0.0       # running mean cost of a Jacobian + LU [s]
        self._t_iter = 0.0       # running mean cost of a residual + solve [s]
        self.stats = dict(n_steps=0, n_rejected=0, n_newton=0, n_factorizations=0, n_residuals=0,
                          n_restarts=0, n_projections=0, n_retries=0, n_refactor_rate=0,
                          n_refactor_cost=0, n_rejected_error=0, n_exact_retries=0)

    # ------------------------------------------------------------------ linear algebra
    def _clock(self) -> float:
        """Wall time [s], or with ``NewtonOptions.factorization_cost`` a count of work (an
        iteration = 1, a factorization = that cost): the reuse decisions are then reproducible."""
        c = self.newton.factorization_cost
        if c is None:
            return time.perf_counter()
        return self.stats["n_newton"] + c * self.stats["n_factorizations"]

    def _factor(self, t, q, v, a, lam, c_m, c_c, c_k, key):
        t0 = self._clock()
        skew = 0.0 if self._exact_next else NEWTON_SKEW_TOL
        self._exact_next = False
        self._approximate = False      # (these factors: of the symmetric part, see _fresh)
        A = self.p.iteration_matrix(t, q, v, a, lam, c_m, c_c, c_k, self.s)
        if not np.all(np.isfinite(A.data)):
            raise _StepFailure("iteration matrix is not finite", Status.NONFINITE)
        previous, self._lu = self._lu, None
        self._lu = factorize(A, self.linear_solver, previous, self._reproducible, skew)
        self._approximate = bool(getattr(self._lu, "approximate", False))
        self._lu_key = key
        self._need_refactor = False
        self._excess_iterations = 0
        ref = getattr(self.p, "corotation_reference", None)
        self._corot_ref = ref(q) if (ref is not None and self.newton.corotate) else None
        if self._corot_ref is not None and self._translations is False:
            self._translations = self._translation_symmetry(t, q, v, a, lam)
        self.stats["n_factorizations"] += 1
        dt = self._clock() - t0
        self._t_fact = 0.7 * self._t_fact + 0.3 * dt if self._t_fact else dt

    def _paid_for(self, it: int) -> bool:
        """True when the iterations a fresh Jacobian would save (it needs about 2) cost more than
        a factorization: in this step, or, with co-rotated factors (which stay usable long
        enough for a slow excess to add up), summed over the steps since the factorization."""
        excess = max(0, it - 2)
        if self._corot_ref is not None:
            self._excess_iterations += excess
            excess = self._excess_iterations
        return excess * self._t_iter > self._t_fact

    def _translation_symmetry(self, t, q, v, a, lam):
        """The coordinates a common translation moves ``(3, n_pos)`` and the total mass, if the
        model is free floating (its residual and constraints do not change under a translation,
        checked once with one residual per axis), else ``None``."""
        rows_of = getattr(self.p, "translation_rows", None)
        if rows_of is None:
            return None
        T = rows_of()
        r0, phi0 = self.p.residual(t, q, v, a, lam)
        d = 1e-3 * self._L
        tol = 100.0 * float(getattr(self.p, "force_noise", 0.0)) + 1e-10 * float(np.abs(r0).max())
        for k in range(3):
            qk = q.copy()
            qk[T[k]] += d
            rk, phik = self.p.residual(t, qk, v, a, lam)
            if np.abs(rk - r0).max() > tol or (phik.size and np.abs(phik - phi0).max() > 1e-9 * d):
                return None
        e = np.zeros((3, self.n))
        for k in range(3):
            e[k, T[k]] = 1.0
        mass = np.array([self.p.momenta(q, e[k])[0][k] for k in range(3)])
        return T, mass

    def _translate_exactly(self, q, dq, r, c):
        """Add to ``dq`` the common translation that makes its momentum balance exact: the rows
        summed over a translation read ``t^T M dq = -c t^T r`` for a free-floating model (its
        forces and constraints are translation invariant), which co-rotated factors satisfy
        only approximately; a translation leaves the constraints and elastic forces unchanged."""
        T, mass = self._translations
        P = self.p.linear_momentum(q, dq) if hasattr(self.p, "linear_momentum") else self.p.momenta(q, dq)[0]
        for k in range(3):
            dq[T[k]] += (-c * r[T[k]].sum() - P[k]) / mass[k]

    def _factorize(self, A):
        """Factors of a matrix apart from the Newton iteration's (initial conditions, projections),
        made in the spare factors (every caller is done with the last ones): these mass matrices
        share a pattern, so PARDISO's symbolic analysis (~4 factorizations) is made once for them
        all. Not for the Newton matrix: the analysis fixes the matching and scaling from the
        values it sees, and a mass matrix's left a shell's modified Newton solves less accurate
        (a hub-and-plate spin-up's angular momentum drift 1.2e-12 -> 1.8e-12)."""
        self._spare = factorize(A, self.linear_solver, self._spare, self._reproducible)
        return self._spare

    def _phi_err(self, phi, inactive):
        if self.m == 0:
            return 0.0
        e = np.abs(phi) / self.phi_w
        if inactive.any():
            e = e[~inactive]
        return float(e.max()) if e.size else 0.0

    def _residual(self, t, q, v, a, lam):
        self.stats["n_residuals"] += 1
        r, phi = self.p.residual(t, q, v, a, lam)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(phi))):
            raise _StepFailure("residual is not finite", Status.NONFINITE)
        return r, phi

    # ------------------------------------------------------------------ initialization
    def initialize(self, t, q, v, h=None) -> State:
        """Project ``q, v`` on the constraints and solve for consistent ``q''``, ``lambda``
        (and, given the step ``h``, the starting value of ``a``)."""
        n, m, s = self.n, self.m, self.s
        q, v = q.copy(), v.copy()
        zero_n, zero_m = np.zeros(n), np.zeros(m)
        inactive = self.p.inactive_rows()
        try:
            for it in range(30):
                _, phi = self._residual(t, q, v, zero_n, zero_m)
                if self._phi_err(phi, inactive) <= 1.0:
                    break
                A = self._factorize(self.p.iteration_matrix(t, q, v, zero_n, zero_m, 1.0, 0.0, 0.0, s))
                rhs = np.concatenate([zero_n, -s * phi])
                rhs[n:][inactive] = 0.0
                q += A.solve(rhs)[:n]
            else:
                raise _StepFailure("position projection did not converge", Status.INITIALIZATION_FAILED)
            A = self._factorize(self.p.iteration_matrix(t, q, v, zero_n, zero_m, 1.0, 0.0, 0.0, s))
            rates = self.p.constraint_rates(t, q, v)
            rhs = np.concatenate([zero_n, -s * rates])
            rhs[n:][inactive] = 0.0
            v += A.solve(rhs)[:n]
            r0, _ = self._residual(t, q, v, zero_n, zero_m)
            gam = self.p.constraint_gamma(t, q, v)
            rhs = np.concatenate([-r0, s * gam])
            rhs[n:][inactive] = 0.0
            x = A.solve(rhs)
        except SingularMatrixError as exc:
            raise _StepFailure(f"singular augmented mass matrix at t = {t:g} ({exc})", Status.SINGULAR)
        acc = x[:n]
        lam = s * x[n:]
        if not (np.all(np.isfinite(acc)) and np.all(np.isfinite(lam))):
            raise _StepFailure("initial accelerations are not finite", Status.SINGULAR)
        self._need_refactor = True
        a0 = acc.copy()
        if h is not None:
            # Arnold & Bruls (2007): a_n approximates q''(t_n + (alpha_m - alpha_f) h); starting
            # from a_0 = q''(t_0) leaves an O(h) transient in accelerations and multipliers.
            am, af, _, _ = self.scheme.coefficients
            d = (am - af) * h
            if d != 0.0:
                q1, v1 = q + d * v + 0.5 * d * d * acc, v + d * acc
                try:
                    r1, _ = self._residual(t + d, q1, v1, zero_n, zero_m)
                    A1 = self._factorize(self.p.iteration_matrix(t + d, q1, v1, zero_n, zero_m, 1.0, 0.0, 0.0, s))
                    rhs = np.concatenate([-r1, s * self.p.constraint_gamma(t + d, q1, v1)])
                    rhs[n:][inactive] = 0.0
                    a1 = A1.solve(rhs)[:n]
                    if np.all(np.isfinite(a1)):
                        a0 = a1
                except (SingularMatrixError, _StepFailure):
                    pass
        return State(t, q, v, acc, a0, lam)

    # ------------------------------------------------------------------ one step
    def _attempt(self, st: State, h: float, fresh: bool):
        n, s = self.n, self.s
        am, af, g, b = self.scheme.coefficients
        beta_p = (1.0 - am) / (h * h * b * (1.0 - af))
        gamma_p = g / (h * b)
        c = 1.0 / beta_p
        tn = st.t + h
        if st.prev is not None:      # predictor: q'' and lambda extrapolated linearly in time
            hp, acc_p, lam_p = st.prev
            acc = st.acc + (h / hp) * (st.acc - acc_p)
            lam = st.lam + (h / hp) * (st.lam - lam_p)
        else:
            acc = st.acc.copy()
            lam = st.lam.copy()
        a1 = ((1.0 - af) * acc + af * st.acc - am * st.a) / (1.0 - am)
        v = st.v + h * ((1.0 - g) * st.a + g * a1)
        q = st.q + h * st.v + h * h * ((0.5 - b) * st.a + b * a1)
        key = (h, self.scheme.rho_inf)
        stale_h = self._lu_key is None or abs(self._lu_key[0] - h) > 1e-9 * h
        if fresh or self._lu is None or stale_h or self._need_refactor:
            self._factor(tn, q, v, acc, lam, 1.0, c * gamma_p, c, key)
            fresh = True
        inactive = self.p.inactive_rows()
        nmax = self.newton.max_iter
        if not fresh and self._t_iter > 0.0:
            # old factors: as many iterations as a factorization costs (up to 4 max_iter), since
            # slow contraction is then cheaper than refactorizing a large model
            nmax = max(nmax, min(4 * nmax, int(self._t_fact / self._t_iter)))
        norm_old, rate, max_rate, lam_old = None, None, 0.0, None
        bumps, norm_first = 0, None
        # old factors of shells that rotated since: solve with them in the shells' rotated bases
        rots = None
        if not fresh and self._corot_ref is not None:
            rots = [(sl, R) for sl, R in self.p.corotations(q, self._corot_ref)
                    if 3.0 - np.trace(R) > 1e-14]
            if rots:              # (the blocks and rotations as arrays for the compiled products)
                rots = (np.array([sl.start for sl, _ in rots], dtype=np.int64),
                        np.array([sl.stop for sl, _ in rots], dtype=np.int64),
                        np.array([R for _, R in rots]))
        r, phi = self._residual(tn, q, v, acc, lam)
        for it in range(1, nmax + 1):
            rhs = np.concatenate([-c * r, -s * phi])
            if inactive.any():
                rhs[n:][inactive] = -(c / s) * lam[inactive]
            if rots:                  # rhs <- Q^T rhs, x <- Q x: R^T / R on each 3-vector
                rotate_blocks(rhs, *rots, False)
            x = self._lu.solve(rhs)
            if rots:
                rotate_blocks(x, *rots, True)
                if self._translations is not None:
                    self._translate_exactly(q, x[:n], r, c)
            self.stats["n_newton"] += 1
            dq = x[:n]
            norm = weighted_max(dq, q, self.newton_scale, self.tol) if n else 0.0
            if not math.isfinite(norm):
                raise _StepFailure("increment is not finite", Status.NONFINITE)
            if norm_old is not None and norm_old > 0:
                rate = norm / norm_old
                if norm_old > 1.0:        # ratios of increments below the tolerance are noise
                    max_rate = max(max_rate, rate)
                # give up early when the contraction cannot reach the tolerance in the iterations
                # left; with fresh factors only when diverging (Newton's rate improves as it
                # converges, a linear extrapolation of an early rate is too pessimistic). One
                # non-contracting iteration is tolerated while the increment stays well below the
                # first one (a transient bump of the fixed-point iteration with old factors).
                if rate >= 1.0:
                    bumps += 1
                    if norm > 1.0 and (bumps > 1 or rate > 4.0 or norm > 1e-2 * norm_first):
                        raise _StepFailure(f"Newton contraction too slow (rate {rate:.3g})")
                elif norm > 1.0 and not fresh and rate ** (nmax - it) / (1.0 - rate) * norm > 1.0:
                    raise _StepFailure(f"Newton contraction too slow (rate {rate:.3g})")
            else:
                norm_first = norm
            dlam = (s / c) * x[n:]
            q += dq
            v += gamma_p * dq
            acc += beta_p * dq
            lam += dlam
            # multipliers: increment relative to the largest multiplier (own test, since their
            # effect on q within one step is scaled by h^2)
            # (floor: a multiplier change whose effect on q within the step is below tol)
            # The floor F = tol L s / c is the multiplier change that moves q by tol in a step;
            # the test asks for 1e-3 F, or for F when the increments no longer contract
            # (round-off, e.g. the stalling residual of stiff ANCF shells).
            lam_ref = max(self._lam_max, float(np.max(np.abs(lam)))) if self.m else 0.0
            F = self.tol * self._L * s / c
            lam_tol = max(self.newton.lam_rtol * lam_ref, 1e-3 * F)
            dl = float(np.max(np.abs(dlam))) if self.m else 0.0
            lam_norm = dl / lam_tol
            lam_est = lam_norm            # error estimate with the multipliers' own contraction
            lrate = None
            if lam_old is not None and lam_old > 0 and lam_norm > 1e-3:
                lrate = lam_norm / lam_old
                lam_est = lrate / (1.0 - lrate) * lam_norm if lrate < 1.0 else np.inf
            if lam_est > 1.0 and lrate is not None and lrate > 0.5 and (
                    dl <= max(self.newton.lam_rtol * lam_ref, F, self._lam_noise) or norm <= 1e-3):
                # noise-limited: as converged as it gets (the multipliers stopped contracting
                # while the coordinates move by less than 1e-3 of their tolerance: what is left
                # is the round-off of stiff constraint forces, e.g. membrane reactions)
                lam_est = 0.0
            lam_old = lam_norm
            if norm <= 1e-3:
                inc_ok = True
            elif rate is None:
                inc_ok = norm <= 1.0
            else:
                inc_ok = rate < 1.0 and rate / (1.0 - rate) * norm <= 1.0
            inc_ok = inc_ok and lam_est <= 1.0
            norm_old = norm
            if self._debug:
                log.debug("t=%.6g it %d: |dq|/tol %.3g, |dlam|/tol %.3g (estimate %.3g), fresh %s",
                          tn, it, norm, lam_norm, lam_est, fresh)
            if inc_ok:
                # converged increments: accept once the constraints hold (cheap check, no forces)
                phi = self.p.constraint_residual(tn, q)
                if self._phi_err(phi, inactive) <= 1.0:
                    if self.m:
                        self._lam_max = max(self._lam_max, float(np.max(np.abs(lam))))
                    a_new = ((1.0 - af) * acc + af * st.acc - am * st.a) / (1.0 - am)
                    return (State(tn, q, v, acc, a_new, lam, (h, st.acc, st.lam)), it, max_rate,
                            fresh, phi)
            r, phi = self._residual(tn, q, v, acc, lam)
        raise _StepFailure(f"no convergence in {nmax} iterations")


    def project(self, st: State, h: float) -> State:
        """Mass-orthogonal projection of ``v`` on ``Phi_q v + Phi_t = 0`` (the hidden velocity
        constraint), keeping ``q``, ``q''``, ``a`` and the multipliers.

        One factorization of ``[M, s Phi_q^T; s Phi_q, 0]`` at the new configuration and one
        solve: the correction is a constraint impulse (``M dv = -Phi_q^T mu``), so the kinetic
        energy can only decrease and linear and angular momentum are unchanged (translation-
        and rotation-invariant constraints). Projecting the accelerations too was tried and
        dropped: modifying ``a`` inside the Newmark recursion dissipates energy secularly
        (10x the drift on a double pendulum).
        """
        n, s = self.n, self.s
        if self.m == 0:
            return st
        inactive = self.p.inactive_rows()
        zero_n, zero_m = np.zeros(n), np.zeros(self.m)
        A = self.p.iteration_matrix(st.t, st.q, st.v, zero_n, zero_m, 1.0, 0.0, 0.0, s)
        P = self._factorize(A)
        self.stats["n_projections"] += 1
        B = A[n:, :n]                                   # s Phi_q
        phi_t = self.p.constraint_phi_t(st.t)
        res = B @ st.v / s + phi_t
        res[inactive] = 0.0
        v = st.v + P.solve(np.concatenate([zero_n, -s * res]))[:n]
        return State(st.t, st.q, v, st.acc, st.a, st.lam, st.prev)

    def step(self, st: State, h: float):
        """One step of size ``h``: returns ``(new_state, iterations, factorizations, phi)``."""
        f0 = self.stats["n_factorizations"]
        t0, r0 = self._clock(), self.stats["n_newton"]
        start_fresh = self._fresh_steps > 0
        if start_fresh:
            self._fresh_steps -= 1
        try:
            if start_fresh:
                new, it, max_rate, fresh, phi = self._fresh(st, h)
            else:
                new, it, max_rate, fresh, phi = self._attempt(st, h, fresh=False)
                if not fresh:
                    self._fresh_backoff = 0
        except (_StepFailure, SingularMatrixError) as exc:
            log.debug("t=%g h=%g: %s; retrying with a fresh Jacobian", st.t, h, exc)
            if start_fresh:
                raise
            # reusing the old factors failed (e.g. a stiff shell rotating): if the failed attempt
            # cost more than a factorization, start the next steps with fresh factors, trying
            # reuse again after 1, 3, 7, ... 63 steps; else go on reusing the retry's factors
            # (a large model whose factorization is dear: a failed attempt is the cheaper risk)
            wasted = self._clock() - t0
            self._fresh_backoff = min(2 * self._fresh_backoff + 1, 63)
            if self._t_fact <= wasted:
                self._fresh_steps = self._fresh_backoff
            self.stats["n_retries"] += 1
            if self.stats["n_factorizations"] > f0 and self._approximate:
                # the failed attempt had fresh factors of the symmetric part already: the same
                # attempt again would fail alike, so the matrix itself now
                self._exact_next = True
                self.stats["n_exact_retries"] += 1
                new, it, max_rate, fresh, phi = self._attempt(st, h, fresh=True)
            else:
                new, it, max_rate, fresh, phi = self._fresh(st, h)
        nf = self.stats["n_factorizations"] - f0
        ni = max(1, self.stats["n_newton"] - r0)
        t_it = (self._clock() - t0 - nf * self._t_fact) / (ni + 1)
        self._t_iter = 0.7 * self._t_iter + 0.3 * max(t_it, 0.0) if self._t_iter else max(t_it, 0.0)
        # refactorize when the contraction is slow, or when the iterations a fresh Jacobian would
        # save (a fresh one needs about 2) cost more than a factorization
        cheap = self._t_fact <= 10.0 * self._t_iter
        hard = 0.5 if self._t_fact <= 40.0 * self._t_iter else 0.8
        if max_rate > max(self.newton.refactor_rate, hard) or (cheap and max_rate > self.newton.refactor_rate):
            self._need_refactor = True
            self.stats["n_refactor_rate"] += 1
            if fresh and self._approximate:
                # fresh factors of the symmetric part that contract slowly: the skew part left out
                # matters here, so the next factorization is of the matrix itself
                self._exact_next = True
        elif not fresh and self._paid_for(it):
            self._need_refactor = True
            self.stats["n_refactor_cost"] += 1
        return new, it, nf, phi

    def _fresh(self, st, h):
        """An attempt with fresh factors; if they were those of the Newton matrix's symmetric part
        (PARDISO's ``L D L^T`` of a matrix within :data:`~petalsim.solvers.linalg.NEWTON_SKEW_TOL`
        of symmetric) and it failed, once more with the factors of the matrix itself before the
        step is cut: the approximation may be what failed."""
        try:
            return self._attempt(st, h, fresh=True)
        except (_StepFailure, SingularMatrixError):
            if not self._approximate:
                raise
            log.debug("t=%g h=%g: retrying with the Newton matrix itself", st.t, h)
            self._exact_next = True
            self.stats["n_exact_retries"] += 1
            return self._attempt(st, h, fresh=True)

    # ------------------------------------------------------------------ driver
    def run(self, q0, v0, t_end: float, dt: float, output_every: int = 1,
            throw: bool = False, on_output=None, keep_states: bool = True) -> IntegrationRecord:
        """Integrate from t = 0 to ``t_end`` with nominal step ``dt``; record every
        ``output_every``-th step (and the last one).

        ``on_output(state, info)`` (optional) is called at every recorded step with the
        :class:`State` and a :class:`StepInfo`; returning True stops the run (status
        ``STOPPED``, the record holds what was computed). ``keep_states=False`` stores no
        coordinate history (long runs that stream their outputs through ``on_output``).
        """
        buf = _Buffers()
        self._on_output = on_output
        self._keep = bool(keep_states)
        status, message = Status.SUCCESS, Status.SUCCESS.value
        st = None
        try:
            st = self.initialize(0.0, np.asarray(q0, float), np.asarray(v0, float), dt)
        except _StepFailure as exc:
            status, message = exc.status, f"{exc.status.value} (at t = 0: {exc.reason})"
        if st is not None:
            self.p.after_step(st.t, st.q, st.v, st.acc, st.lam)
            try:
                self._record(buf, st)
                loop = self._loop if self.control is None else self._loop_adaptive
                status, message, st = loop(buf, st, t_end, dt, output_every)
            except _Stopped as stop:
                status, message, st = Status.STOPPED, stop.message, stop.state
        rec = self._finish(buf, status, message, st)
        if throw and not status.success:
            raise ConvergenceError(message, partial=rec)
        return rec

    def _try(self, st, h):
        """One step attempt of size ``h``: ``("ok", new, it, nf, phi)``, ``("event", fraction,
        new, it, nf, phi)`` (a latch crossed inside the step at ``fraction`` of it) or
        ``("failed", status, reason)``."""
        try:
            new, it, nf, phi = self.step(st, h)
        except (_StepFailure, SingularMatrixError) as exc:
            self.stats["n_rejected"] += 1
            status = exc.status if isinstance(exc, _StepFailure) else Status.SINGULAR
            reason = exc.reason if isinstance(exc, _StepFailure) else str(exc)
            self._need_refactor = True
            return ("failed", status, reason)
        frac = self.p.event_fraction(new.q) if hasattr(self.p, "event_fraction") else None
        if frac is not None:
            return ("event", frac, new, it, nf, phi)
        return ("ok", new, it, nf, phi)

    def _accept(self, buf, new, h, it, nf, phi):
        """Book a converged step (projection, records, the problem's after-step hook and a
        restart it asks for); returns ``(state, None)`` or ``(state, (status, message))``."""
        if self.projection:
            new = self.project(new, h)
        st = new
        self.stats["n_steps"] += 1
        buf.st_t.append(st.t)
        buf.st_h.append(h)
        buf.st_it.append(it)
        buf.st_fact.append(nf)
        buf.st_phi.append(self.p.constraint_violation(phi))
        if self.p.after_step(st.t, st.q, st.v, st.acc, st.lam):
            self.stats["n_restarts"] += 1
            try:
                # a_0 = q''(t+), without Arnold and Bruls' shift to t + (alpha_m - alpha_f) h:
                # the shift is a Taylor step of a smooth q'', which a constraint switch (a latch's
                # velocity jump, a release) breaks, and alpha_m < alpha_f takes it back across the
                # switch. On the elastic hinge's latch (a step shortened to 0.17 ms to end there)
                # it made |a_0| 3.7e7 m/s^2 against |q''| 5.7e3: eight Newton failures in a row
                # and 16 factorizations, steps cut to 32 us and a hundred to grow back.
                st = self.initialize(st.t, st.q, st.v)
            except _StepFailure as exc:
                return st, (exc.status, f"{exc.status.value} (restart at t = {st.t:g}: {exc.reason})")
        return st, None

    def _gave_up(self, buf, st, status, reason, cuts):
        final = status if status in (Status.NONFINITE, Status.SINGULAR) else Status.NEWTON_FAILED
        msg = (f"{final.value} (stopped at t = {st.t:.6g} s after {cuts} step "
               f"cuts; last failure: {reason})")
        if buf.time and buf.time[-1] != st.t:
            self._record(buf, st)
        return final, msg, st

    def _loop(self, buf, st, t_end, dt, output_every):
        n_nominal = int(math.ceil(t_end / dt - 1e-9)) if t_end > 0 else 0
        h_cur, since_cut, cuts = dt, 0, 0
        h_event, n_event = None, 0
        for k in range(n_nominal):
            t_target = min((k + 1) * dt, t_end)
            while t_target - st.t > 1e-12 * dt:
                h = min(h_cur, t_target - st.t)
                if t_target - (st.t + h) < 1e-9 * dt:
                    h = t_target - st.t
                if h_event is not None:
                    h = min(h, h_event)
                res = self._try(st, h)
                if res[0] == "failed":
                    cuts += 1
                    h_cur = 0.5 * h
                    since_cut = 0
                    log.info("t=%g: step h=%g failed (%s); cutting to %g", st.t, h, res[2], h_cur)
                    if h_cur < dt / 2.0 ** self.newton.max_step_cuts:
                        return self._gave_up(buf, st, res[1], res[2], cuts)
                    continue
                if res[0] == "event" and n_event < 20:
                    # an event (latch) inside the step: retake it ending at the crossing (secant)
                    n_event += 1
                    h_event = max(res[1], 1e-3) * h
                    continue
                if res[0] == "event":              # 20 retakes: accept the step as it is
                    res = ("ok", *res[2:])
                h_event, n_event = None, 0
                new = res[1]
                if abs(new.t - t_target) < 1e-9 * dt:
                    new.t = t_target
                st, failure = self._accept(buf, new, h, *res[2:])
                if failure is not None:
                    return failure[0], failure[1], st
                since_cut += 1
                if h_cur < dt and since_cut >= 4:
                    h_cur, since_cut = min(dt, 2.0 * h_cur), 0
            if (k + 1) % output_every == 0 or k == n_nominal - 1:
                self._record(buf, st)
        return Status.SUCCESS, Status.SUCCESS.value, st

    def _error(self, st, new, h) -> float:
        """Local error estimate of a step, in units of the tolerance: the Newmark family's
        leading term ``h^3 |beta - 1/6| q^(3)`` (Zienkiewicz & Xie 1991 estimate it by
        ``h^2 (q''_{n+1} - q''_n)``), with ``q^(3)`` from the accelerations two steps apart,
        ``(q''_{n+1} - q''_{n-1}) / (h_n + h_{n-1})``, RMS over the coordinates weighted by
        ``tol * coordinate_scale``.

        Why two steps: the index-3 scheme leaves a decaying alternation in the accelerations (the
        multipliers' transient, unresolved high modes: what ``rho_inf`` damps, and a change of
        step size excites), which cancels there; in a one-step difference it made the estimate
        jump by 3x from step to step, and the step size cycle through rejections (a rigid
        pendulum: 2.4x the steps; a stiff spring-damper: steps at half the size). The alternation
        it no longer sees is what ``rho_inf`` is for: on thin ANCF shells at ``rho_inf`` = 0.9 it
        decays so slowly that the predictor's first increment diverges at the longer steps (the
        all-petals deployment: Newton failures at every other step, 2.6x the wall time of
        ``rho_inf`` = 0.7). Counting an ANCF shell's slopes as the displacements they cause
        over an element (smaller by the element size over the model length) failed the same way."""
        b = self.scheme.coefficients[3]
        if st.prev is None:
            jerk = (new.acc - st.acc) / h
        else:
            jerk = (new.acc - st.prev[1]) / (h + st.prev[0])
        e = (h ** 3 * abs(b - 1.0 / 6.0)) * jerk * self._inv_tol
        return float(np.sqrt(np.mean(e * e))) if e.size else 0.0

    def _loop_adaptive(self, buf, st, t_end, dt, output_every):
        """Error-controlled steps with dense output. A step's size follows the error estimate
        (up to ``StepControl.h_max``) and stays the same from step to step unless the estimate
        asks otherwise (a new size costs a factorization); steps end at ``t_end`` and at the
        problem's breakpoints (where a drive law is not smooth), the last two before one of
        equal size. The outputs every ``H = output_every dt`` are interpolated in the step that
        contains them (:func:`interpolate_state`); a step whose error estimate exceeds the
        tolerance is retaken smaller."""
        ctl = self.control
        self._inv_tol = 1.0 / (ctl.tol * self.scale)           # the error's weights (see _error)
        H = dt * output_every
        h_max = ctl.h_max if ctl.h_max is not None else math.inf
        h_min = dt / 2.0 ** self.newton.max_step_cuts
        eps = 1e-9 * dt
        bp = getattr(self.p, "breakpoints", None)
        stops = [float(b) for b in (bp() if bp is not None else ()) if eps < b < t_end - eps] + [t_end]
        n_out = int(math.ceil(t_end / H - 1e-9)) if t_end > 0 else 0
        k_out = 1
        h_want, cuts, held, recent = min(dt, h_max), 0, 0, []
        while t_end - st.t > 1e-12 * dt:
            while stops[0] <= st.t + eps:
                stops.pop(0)
            left = stops[0] - st.t
            h = min(h_want, h_max)
            if h >= left - eps:
                h = left
            elif 2.0 * h > left:            # two equal steps to the stop, not a step and a sliver
                h = 0.5 * left
            res = self._try(st, h)
            if res[0] == "failed":
                cuts += 1
                h_want = 0.5 * h
                held = 4
                log.info("t=%g: step h=%g failed (%s); cutting to %g", st.t, h, res[2], h_want)
                if h_want < h_min:
                    return self._gave_up(buf, st, res[1], res[2], cuts)
                continue
            if res[0] == "event":
                # a latch inside the step: take steps ending at the crossing (secant)
                h_ev = max(res[1], 1e-3) * h
                for _ in range(20):
                    res = self._try(st, h_ev)
                    if res[0] != "event":
                        break
                    h_ev = max(res[1], 1e-3) * h_ev
                if res[0] == "event":
                    res = ("ok", *res[2:])
                if res[0] == "failed":
                    h_want = 0.5 * h
                    continue
                h = h_ev
            new = res[1]
            err = self._error(st, new, h)
            if err > 1.0 and h > h_min:
                self.stats["n_rejected_error"] += 1
                h_want = h * max(0.2, 0.9 * err ** (-1.0 / 3.0))
                recent = []
                continue
            if abs(new.t - stops[0]) < eps:
                new.t = stops[0]
            prev = st
            st, failure = self._accept(buf, new, h, *res[2:])
            while k_out <= n_out:
                t_out = min(k_out * H, t_end)
                if t_out > new.t + eps:
                    break
                near_end = abs(t_out - new.t) <= eps
                if near_end:
                    self._record(buf, dataclasses.replace(st, t=t_out))
                else:      # the solution's constraint violation: that of the step's two ends
                    self._record(buf, interpolate_state(prev, new, t_out), interpolated=True)
                k_out += 1
            if failure is not None:
                return failure[0], failure[1], st
            # grow only when the estimates of the last three steps leave room for half as much
            # again: a new step size costs a factorization, and the estimate alternates from
            # step to step with the scheme's decaying high-frequency response (a step shortened
            # to reach a stop keeps the size asked for; after a Newton failure, no growth for 4
            # steps: the size that failed would fail again)
            recent = (recent + [err])[-3:]
            worst = max(recent)
            grow = ctl.grow if worst == 0.0 else min(ctl.grow, 0.9 * worst ** (-1.0 / 3.0))
            if held > 0:
                held -= 1
            elif grow >= 1.5 and len(recent) == 3:
                h_want = min(max(h_want, h * grow), h_max)
                recent = []
        return Status.SUCCESS, Status.SUCCESS.value, st

    def _record(self, buf, st, interpolated: bool = False):
        """Record an output state. An interpolated one (inside a step) reports as its
        ``constraint_violation`` the solver's, the larger of the step's two ends (the
        interpolant's own, ~1e-8 m on the telescope, says nothing about the solution)."""
        phi_step = None
        if interpolated and buf.st_phi:
            phi_step = float(max(buf.st_phi[-2:]))
        buf.time.append(st.t)
        if self._keep:
            buf.q.append(st.q.copy())
            buf.v.append(st.v.copy())
            buf.acc.append(st.acc.copy())
            buf.lam.append(st.lam.copy())
            out = self.p.output(st.t, st.q, st.v, st.acc, st.lam)
            if phi_step is not None and "constraint_violation" in out:
                out["constraint_violation"] = phi_step
            for k, val in out.items():
                buf.outputs.setdefault(k, []).append(val)
        if self._on_output is not None:
            info = StepInfo(int(self.stats["n_steps"]), int(buf.st_it[-1]) if buf.st_it else 0,
                            int(buf.st_fact[-1]) if buf.st_fact else 0,
                            float(buf.st_h[-1]) if buf.st_h else 0.0, dict(self.stats),
                            interpolated, phi_step)
            if self._on_output(st, info):
                raise _Stopped(f"{Status.STOPPED.value} at t = {st.t:.6g} s", st)

    def _finish(self, buf, status, message, st) -> IntegrationRecord:
        def arr(x, width):
            if not self._keep:
                return np.zeros((0, width))
            return np.array(x, dtype=float) if x else np.zeros((0, width))
        outputs = {k: np.array(v) for k, v in buf.outputs.items()}
        steps = dict(time=np.array(buf.st_t), h=np.array(buf.st_h),
                     newton_iterations=np.array(buf.st_it, dtype=int),
                     factorizations=np.array(buf.st_fact, dtype=int),
                     constraint_violation=np.array(buf.st_phi))
        return IntegrationRecord(np.array(buf.time, dtype=float), arr(buf.q, self.n),
                                 arr(buf.v, self.n), arr(buf.acc, self.n), arr(buf.lam, self.m),
                                 outputs, steps, dict(self.stats), status, message, st)


def interpolate_state(a: State, b: State, t: float) -> State:
    """The state at ``t`` inside the step from ``a`` to ``b``: cubic Hermite interpolation of
    ``q`` from ``q, q'`` at both ends and of ``q'`` from ``q', q''`` (both exact for cubics, local
    error ``h^4 / 384`` times the fourth derivative, below the scheme's ``O(h^3)`` per step), ``q''``,
    the scheme's ``a`` and the multipliers linear. The interpolant meets the constraints to the
    same order (the outputs it feeds are not projected)."""
    h = b.t - a.t
    s = (t - a.t) / h
    h00, h10 = (1.0 + 2.0 * s) * (1.0 - s) ** 2, s * (1.0 - s) ** 2
    h01, h11 = s * s * (3.0 - 2.0 * s), s * s * (s - 1.0)
    q = h00 * a.q + (h10 * h) * a.v + h01 * b.q + (h11 * h) * b.v
    v = h00 * a.v + (h10 * h) * a.acc + h01 * b.v + (h11 * h) * b.acc
    return State(float(t), q, v, (1.0 - s) * a.acc + s * b.acc, (1.0 - s) * a.a + s * b.a,
                 (1.0 - s) * a.lam + s * b.lam)


def integrate(problem: Problem, t_end: float, dt: float, rho_inf: float = 0.9, output_every: int = 1,
              newton: NewtonOptions | None = None, q0=None, v0=None, throw: bool = False,
              step_control: StepControl | None = None) -> IntegrationRecord:
    """Integrate ``problem`` from t = 0 to ``t_end`` [s] with nominal step ``dt`` [s].

    Raises
    ------
    InputError
        ``dt <= 0``, ``t_end < 0``, ``rho_inf`` outside [0, 1] or ``output_every < 1``.
    ConvergenceError
        Only with ``throw=True``, when the run stops early (``partial`` holds the record).
    """
    te, dt_f, oe = check_run_arguments(t_end, dt, output_every)
    scheme = GeneralizedAlpha(rho_inf)
    integ = Integrator(problem, scheme, newton or NewtonOptions(), step_control)
    return integ.run(q0, v0, te, dt_f, oe, throw)
