"""Index-3 generalized-alpha integration of constrained mechanical systems,
``M(q) q'' + Phi_q^T lambda = Q(q, q', t)``, ``Phi(q, t) = 0``: :class:`Integrator` and
:func:`integrate`.

The parts: the scheme (:mod:`~petalsim.solvers.scheme`), the Newton iteration
(:mod:`~petalsim.solvers.newton`) with its factor reuse (:mod:`~petalsim.solvers.reuse`) and
co-rotated factors (:mod:`~petalsim.solvers.corotation`), the consistent start and velocity
projection (:mod:`~petalsim.solvers.consistent`), step control
(:mod:`~petalsim.solvers.stepping`), dense output (:mod:`~petalsim.solvers.dense_output`) and
recording (:mod:`~petalsim.solvers.record`); what the model provides:
:class:`~petalsim.solvers.problem.Problem`.
"""
from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ..errors import ConvergenceError, InputError
from .consistent import ConstraintProjection
from .dense_output import interpolate_state
from .linalg import resolve_linear_solver
from .newton import Newton, StepFailure
from .options import NewtonOptions, StepControl, check_run_arguments
from .problem import Problem
from .record import IntegrationRecord, Recorder, State
from .reuse import ReuseCosts, default_factorization_cost
from .scheme import GeneralizedAlpha
from .status import Status
from .stepping import adaptive_steps, fixed_steps

__all__ = ["GeneralizedAlpha", "IntegrationRecord", "Integrator", "NewtonOptions", "StepControl",
           "check_run_arguments", "integrate", "interpolate_state"]


class _Stopped(Exception):
    """The ``on_output`` callback asked to stop at ``state``."""

    def __init__(self, message: str, state: State):
        super().__init__(message)
        self.message = message
        self.state = state


class Integrator:
    """Index-3 generalized-alpha with Newton, factor reuse and step cuts; fixed steps, or with
    ``control`` (:class:`StepControl`) error-controlled ones. ``clock``: the wall clock [s] the
    factor reuse measures with when ``NewtonOptions.factorization_cost`` is ``None`` and
    ``PETALSIM_FACTORIZATION_COST`` is not set (:mod:`petalsim.solvers.reuse`)."""

    def __init__(self, problem: Problem, scheme: GeneralizedAlpha, newton: NewtonOptions,
                 control: StepControl | None = None, clock: Callable[[], float] = time.perf_counter):
        if not isinstance(problem, Problem):
            raise InputError(f"problem: must be a petalsim.solvers.Problem (System.compile() "
                             f"builds one), got {type(problem).__name__}")
        self.p = problem
        self.control = control
        self.scheme = scheme
        self.newton = newton
        self.n, self.m = problem.n, problem.m
        self.scale = np.asarray(problem.coordinate_scale, dtype=float)
        self.linear_solver = resolve_linear_solver(newton.linear_solver)
        self.stats = dict(n_steps=0, n_rejected=0, n_newton=0, n_factorizations=0, n_residuals=0,
                          n_restarts=0, n_projections=0, n_retries=0, n_refactor_rate=0,
                          n_refactor_cost=0, n_rejected_error=0, n_exact_retries=0)
        cost = newton.factorization_cost
        # counted work makes the reuse decisions reproducible; the solves are then made so too
        self.reuse = ReuseCosts(self.stats, cost if cost is not None else default_factorization_cost(),
                                clock)
        self.iteration = Newton(problem, scheme, newton, control, self.stats, self.reuse,
                                self.linear_solver)
        self.constraints = ConstraintProjection(self.iteration)
        proj = newton.projection
        self.projection = (scheme.rho_inf == 1.0) if proj is None else bool(proj)

    def initialize(self, t, q, v, h=None) -> State:
        """Project ``q, v`` on the constraints and solve for consistent ``q''``, ``lambda``
        (and, given the step ``h``, the starting value of ``a``)."""
        return self.constraints.initialize(t, q, v, h)

    def project(self, st: State) -> State:
        """Mass-orthogonal projection of ``v`` on the velocity constraints
        (:meth:`ConstraintProjection.project <petalsim.solvers.consistent.ConstraintProjection.project>`)."""
        return self.constraints.project(st)

    def step(self, st: State, h: float):
        """One step of size ``h``: returns ``(new_state, iterations, factorizations, phi)``."""
        return self.iteration.step(st, h)

    def run(self, q0, v0, t_end: float, dt: float, output_every: int = 1,
            throw: bool = False, on_output=None, keep_states: bool = True) -> IntegrationRecord:
        """Integrate from t = 0 to ``t_end`` with nominal step ``dt``; record every
        ``output_every``-th step (and the last one).

        ``on_output(state, info)`` (optional) is called at every recorded step with the
        :class:`State` and a :class:`StepInfo`; returning True stops the run (status
        ``STOPPED``, the record holds what was computed). ``keep_states=False`` stores no
        coordinate history (long runs that stream their outputs through ``on_output``).
        """
        rec = Recorder(self.p, keep_states, on_output)
        status, message = Status.SUCCESS, Status.SUCCESS.value
        st = None
        try:
            st = self.initialize(0.0, np.asarray(q0, float), np.asarray(v0, float), dt)
        except StepFailure as exc:
            status, message = exc.status, f"{exc.status.value} (at t = 0: {exc.reason})"
        if st is not None:
            self.p.after_step(st.t, st.q, st.v, st.acc, st.lam)
            try:
                self._record(rec, st)
                drive = fixed_steps if self.control is None else adaptive_steps
                status, message, st = drive(self, rec, st, t_end, dt, output_every)
            except _Stopped as stop:
                status, message, st = Status.STOPPED, stop.message, stop.state
        record = rec.finish(self.n, self.m, self.stats, status, message, st)
        if throw and not status.success:
            raise ConvergenceError(message, partial=record)
        return record

    def _accept(self, rec: Recorder, new: State, h, it, nf, phi):
        """Book a converged step (projection, records, the problem's after-step hook and a
        restart it asks for); returns ``(state, None)`` or ``(state, (status, message))``."""
        st = self.project(new) if self.projection else new
        self.stats["n_steps"] += 1
        rec.book_step(st.t, h, it, nf, self.p.constraint_violation(phi))
        if self.p.after_step(st.t, st.q, st.v, st.acc, st.lam):
            self.stats["n_restarts"] += 1
            try:
                # a_0 = q''(t+), without the shift to t + (alpha_m - alpha_f) h: the shift is a
                # Taylor step of a smooth q'', which a constraint switch (a latch's velocity
                # jump, a release) breaks, and alpha_m < alpha_f takes it back across the switch
                st = self.initialize(st.t, st.q, st.v)
            except StepFailure as exc:
                return st, (exc.status, f"{exc.status.value} (restart at t = {st.t:g}: {exc.reason})")
        return st, None

    def _record(self, rec: Recorder, st: State, interpolated: bool = False):
        """Record an output state (:meth:`Recorder.record`); the callback may stop the run."""
        if rec.record(st, self.stats, interpolated):
            raise _Stopped(f"{Status.STOPPED.value} at t = {st.t:.6g} s", st)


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
