"""The modified Newton iteration of one generalized-alpha step (on ``dq``, with
``dv = gamma' dq``, ``dq'' = beta' dq``; :mod:`petalsim.solvers.scheme`)::

    [ c S_t      s Phi_q^T ] [ dq  ]   [ -c r   ]     c = 1 / beta' = h^2 beta (1 - alpha_f) / (1 - alpha_m)
    [ s Phi_q    0         ] [ dmu ] = [ -s Phi ]     lambda = (s / c) mu

the equation rows multiplied by ``c`` and the constraint rows and multipliers by the mass scale
``s`` of the problem (Bottasso, Bauchau and Cardona 2007, "Time-step-size-independent
conditioning and sensitivity to perturbations in the numerical solution of index three
differential algebraic equations": the condition number stays bounded as ``h -> 0`` instead of
growing like ``h^-4``); ``c S_t = M + c gamma' C_t + c K_t``. The factors are reused across
iterations and steps (:mod:`petalsim.solvers.reuse`), solved co-rotated
(:mod:`petalsim.solvers.corotation`).

Convergence (force residuals are not used: for ANCF shells they stall at round-off of the
membrane forces while the increments still converge):

- coordinates: the increment weighted by ``tol * max(w_i, |q_i|)`` (``w`` the problem's
  ``newton_scale``), max norm, with the contraction estimate ``rate / (1 - rate) |dq|_w <= 1``;
- multipliers: the increment relative to ``lam_rtol`` times the largest multiplier so far, with
  their own contraction estimate (their effect on ``q`` within a step is scaled by ``h^2``);
  floor ``1e-3 F``, ``F = tol L s / c`` (the multiplier change that moves ``q`` by ``tol`` in a
  step), relaxed to ``F`` or to ten times the problem's ``force_noise`` once the increments stop
  contracting (round-off), or accepted once they stop contracting while the coordinate
  increments are below 1e-3 of their tolerance;
- constraints: every residual below ``phi_tol`` in its own scale, on the updated coordinates.

In an error-controlled run ``tol`` and ``phi_tol`` are no tighter than
``StepControl.newton_fraction`` times the step tolerance.
"""
from __future__ import annotations

import logging
import math

import numpy as np

from ._newton_numba import weighted_max
from .corotation import Corotation
from .factor_check import SingularMatrixError
from .linalg import NEWTON_SKEW_TOL, factorize
from .options import NewtonOptions, StepControl
from .problem import Problem
from .record import State
from .reuse import ReuseCosts
from .scheme import GeneralizedAlpha
from .status import Status

log = logging.getLogger(__name__)


class StepFailure(Exception):
    """A step attempt that did not converge (``status``: why, for the run's message)."""

    def __init__(self, reason: str, status: Status = Status.NEWTON_FAILED):
        super().__init__(reason)
        self.reason = reason
        self.status = status


def _contraction_failure(rate, norm, norm_first, bumps, fresh, iterations_left) -> bool:
    """True when the contraction cannot reach the tolerance in the iterations left; with fresh
    factors only when diverging (Newton's rate improves as it converges, a linear extrapolation
    of an early rate is too pessimistic). One non-contracting iteration is tolerated while the
    increment stays well below the first one (a transient bump of the fixed-point iteration
    with old factors)."""
    if rate >= 1.0:
        return norm > 1.0 and (bumps > 1 or rate > 4.0 or norm > 1e-2 * norm_first)
    return norm > 1.0 and not fresh and rate ** iterations_left / (1.0 - rate) * norm > 1.0


def _increments_converged(norm, rate) -> bool:
    """The coordinate test: below 1e-3 of the tolerance, or within it with the contraction
    estimate."""
    if norm <= 1e-3:
        return True
    if rate is None:
        return norm <= 1.0
    return rate < 1.0 and rate / (1.0 - rate) * norm <= 1.0


class _MultiplierTest:
    """The multipliers' own convergence test over the iterations of one attempt."""

    def __init__(self, lam_rtol, lam_max, floor, noise):
        self.lam_rtol, self.lam_max, self.floor, self.noise = lam_rtol, lam_max, floor, noise
        self.previous = None

    def estimate(self, lam, dlam, norm):
        """``(|dlam| / tol, error estimate)`` in units of the tolerance (0: noise-limited)."""
        lam_ref = max(self.lam_max, float(np.max(np.abs(lam)))) if lam.size else 0.0
        lam_tol = max(self.lam_rtol * lam_ref, 1e-3 * self.floor)
        dl = float(np.max(np.abs(dlam))) if lam.size else 0.0
        lam_norm = dl / lam_tol
        lam_est = lam_norm
        lrate = None
        if self.previous is not None and self.previous > 0 and lam_norm > 1e-3:
            lrate = lam_norm / self.previous
            lam_est = lrate / (1.0 - lrate) * lam_norm if lrate < 1.0 else np.inf
        if lam_est > 1.0 and lrate is not None and lrate > 0.5 and (
                dl <= max(self.lam_rtol * lam_ref, self.floor, self.noise) or norm <= 1e-3):
            # noise-limited: the multipliers stopped contracting while the coordinates move by
            # less than 1e-3 of their tolerance (the round-off of stiff constraint forces)
            lam_est = 0.0
        self.previous = lam_norm
        return lam_norm, lam_est


class Newton:
    """Modified Newton for the steps of one run: the factors, their reuse and co-rotation, the
    convergence tests; :meth:`step` with the retries of a failed attempt."""

    def __init__(self, problem: Problem, scheme: GeneralizedAlpha, options: NewtonOptions,
                 control: StepControl | None, stats: dict, reuse: ReuseCosts, linear_solver: str):
        self.p, self.scheme, self.options, self.stats, self.reuse = problem, scheme, options, stats, reuse
        self.linear_solver = linear_solver
        self.n, self.m = problem.n, problem.m
        scale = np.asarray(problem.coordinate_scale, dtype=float)
        self.weights = np.ascontiguousarray(np.broadcast_to(
            np.asarray(problem.newton_scale, dtype=float), (self.n,)))
        # an error-controlled run's tolerances no tighter than a fraction of its error tolerance
        floor = control.newton_fraction * control.tol if control is not None else 0.0
        self.tol = max(options.tol, floor)
        self.phi_w = max(options.phi_tol, floor) * np.asarray(problem.constraint_scale, dtype=float)
        self.s = float(problem.mass_scale)
        self.length = float(np.max(scale)) if self.n else 1.0
        self.factors = None
        self._factors_h = None
        self._need_refactor = True
        self._exact_next = False     # the next factorization of the matrix itself (see _fresh)
        self.approximate = False     # the last factorization was of the symmetric part
        self.corotation = Corotation(problem, options.corotate, self.length)
        self._lam_max = 0.0          # largest multiplier seen (scale of the multiplier test)
        self._lam_noise = 10.0 * float(problem.force_noise)
        self._debug = log.isEnabledFor(logging.DEBUG)

    def invalidate(self) -> None:
        """The next attempt refactorizes (after a failed step, or a restart)."""
        self._need_refactor = True

    def residual(self, t, q, v, a, lam):
        """The problem's residual, counted; a non-finite one fails the step."""
        self.stats["n_residuals"] += 1
        r, phi = self.p.residual(t, q, v, a, lam)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(phi))):
            raise StepFailure("residual is not finite", Status.NONFINITE)
        return r, phi

    def phi_error(self, phi, inactive) -> float:
        """The largest constraint residual in units of its tolerance (switched-off rows left
        out)."""
        if self.m == 0:
            return 0.0
        e = np.abs(phi) / self.phi_w
        if inactive.any():
            e = e[~inactive]
        return float(e.max()) if e.size else 0.0

    def _factor(self, t, q, v, a, lam, c_m, c_c, c_k, h):
        t0 = self.reuse.now()
        skew = 0.0 if self._exact_next else NEWTON_SKEW_TOL
        self._exact_next = False
        self.approximate = False
        A = self.p.iteration_matrix(t, q, v, a, lam, c_m, c_c, c_k, self.s)
        if not np.all(np.isfinite(A.data)):
            raise StepFailure("iteration matrix is not finite", Status.NONFINITE)
        previous, self.factors = self.factors, None
        self.factors = factorize(A, self.linear_solver, previous, self.reuse.counted, skew)
        self.approximate = bool(self.factors.approximate)
        self._factors_h = h
        self._need_refactor = False
        self.corotation.rebase(t, q, v, a, lam)
        self.stats["n_factorizations"] += 1
        self.reuse.factorized(t0)

    def attempt(self, st: State, h: float, fresh: bool):
        """One Newton solve of the step ``h`` from ``st`` (``fresh``: with new factors):
        ``(state, iterations, worst rate, fresh, phi)``; :class:`StepFailure` when it fails."""
        n, s = self.n, self.s
        beta_p, gamma_p, c = self.scheme.newton_coefficients(h)
        tn = st.t + h
        q, v, acc, lam = self.scheme.predict(st, h)
        stale_h = self._factors_h is None or abs(self._factors_h - h) > 1e-9 * h
        if fresh or self.factors is None or stale_h or self._need_refactor:
            self._factor(tn, q, v, acc, lam, 1.0, c * gamma_p, c, h)
            fresh = True
        inactive = self.p.inactive_rows()
        nmax = self.options.max_iter if fresh else self.reuse.iteration_budget(self.options.max_iter)
        rots = None if fresh or not self.corotation.active else self.corotation.rotations(q)
        lam_test = _MultiplierTest(self.options.lam_rtol, self._lam_max, self.tol * self.length * s / c,
                                   self._lam_noise)
        norm_old, rate, max_rate, bumps, norm_first = None, None, 0.0, 0, None
        r, phi = self.residual(tn, q, v, acc, lam)
        for it in range(1, nmax + 1):
            rhs = np.concatenate([-c * r, -s * phi])
            if inactive.any():
                rhs[n:][inactive] = -(c / s) * lam[inactive]
            if rots is not None:
                x = self.corotation.solve(self.factors, rhs, rots, q, r, c)
            else:
                x = self.factors.solve(rhs)
            self.stats["n_newton"] += 1
            dq = x[:n]
            norm = weighted_max(dq, q, self.weights, self.tol) if n else 0.0
            if not math.isfinite(norm):
                raise StepFailure("increment is not finite", Status.NONFINITE)
            if norm_old is not None and norm_old > 0:
                rate = norm / norm_old
                if norm_old > 1.0:        # ratios of increments below the tolerance are noise
                    max_rate = max(max_rate, rate)
                bumps += rate >= 1.0
                if _contraction_failure(rate, norm, norm_first, bumps, fresh, nmax - it):
                    raise StepFailure(f"Newton contraction too slow (rate {rate:.3g})")
            else:
                norm_first = norm
            dlam = (s / c) * x[n:]
            q += dq
            v += gamma_p * dq
            acc += beta_p * dq
            lam += dlam
            lam_norm, lam_est = lam_test.estimate(lam, dlam, norm)
            converged = _increments_converged(norm, rate) and lam_est <= 1.0
            norm_old = norm
            if self._debug:
                log.debug("t=%.6g it %d: |dq|/tol %.3g, |dlam|/tol %.3g (estimate %.3g), fresh %s",
                          tn, it, norm, lam_norm, lam_est, fresh)
            if converged:
                # converged increments: accept once the constraints hold (cheap check, no forces)
                phi = self.p.constraint_residual(tn, q)
                if self.phi_error(phi, inactive) <= 1.0:
                    if self.m:
                        self._lam_max = max(self._lam_max, float(np.max(np.abs(lam))))
                    a_new = self.scheme.alpha_acceleration(acc, st)
                    return State(tn, q, v, acc, a_new, lam, (h, st.acc, st.lam)), it, max_rate, fresh, phi
            r, phi = self.residual(tn, q, v, acc, lam)
        raise StepFailure(f"no convergence in {nmax} iterations")

    def step(self, st: State, h: float):
        """One step of size ``h``: ``(new_state, iterations, factorizations, phi)``. An attempt
        with old factors that fails is retried with fresh ones; the reuse decisions for the next
        step follow (:mod:`petalsim.solvers.reuse`)."""
        f0 = self.stats["n_factorizations"]
        t0, r0 = self.reuse.now(), self.stats["n_newton"]
        start_fresh = self.reuse.take_fresh_step()
        try:
            if start_fresh:
                new, it, max_rate, fresh, phi = self._fresh(st, h)
            else:
                new, it, max_rate, fresh, phi = self.attempt(st, h, fresh=False)
                if not fresh:
                    self.reuse.reuse_succeeded()
        except (StepFailure, SingularMatrixError) as exc:
            log.debug("t=%g h=%g: %s; retrying with a fresh Jacobian", st.t, h, exc)
            if start_fresh:
                raise
            self.reuse.reuse_failed(self.reuse.now() - t0)
            self.stats["n_retries"] += 1
            if self.stats["n_factorizations"] > f0 and self.approximate:
                # the failed attempt had fresh factors of the symmetric part already: the same
                # attempt again would fail alike, so the matrix itself now
                self._exact_next = True
                self.stats["n_exact_retries"] += 1
                new, it, max_rate, fresh, phi = self.attempt(st, h, fresh=True)
            else:
                new, it, max_rate, fresh, phi = self._fresh(st, h)
        nf = self.stats["n_factorizations"] - f0
        self.reuse.stepped(t0, nf, self.stats["n_newton"] - r0)
        if self.reuse.contraction_too_slow(max_rate, self.options.refactor_rate):
            self._need_refactor = True
            self.stats["n_refactor_rate"] += 1
            if fresh and self.approximate:
                # fresh factors of the symmetric part that contract slowly: the skew part left out
                # matters here, so the next factorization is of the matrix itself
                self._exact_next = True
        elif not fresh and self.reuse.paid_for(it, self.corotation.active):
            self._need_refactor = True
            self.stats["n_refactor_cost"] += 1
        return new, it, nf, phi

    def _fresh(self, st, h):
        """An attempt with fresh factors; if they were those of the Newton matrix's symmetric part
        (:data:`~petalsim.solvers.linalg.NEWTON_SKEW_TOL`) and it failed, once more with the
        factors of the matrix itself before the step is cut: the approximation may be what
        failed."""
        try:
            return self.attempt(st, h, fresh=True)
        except (StepFailure, SingularMatrixError):
            if not self.approximate:
                raise
            log.debug("t=%g h=%g: retrying with the Newton matrix itself", st.t, h)
            self._exact_next = True
            self.stats["n_exact_retries"] += 1
            return self.attempt(st, h, fresh=True)
