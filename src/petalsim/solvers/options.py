"""Settings of the time integration: :class:`NewtonOptions` the tolerances and limits of the
Newton iteration, :class:`StepControl` the error-controlled step size; :func:`check_run_arguments`
validates the run's time arguments (the scheme's parameters:
:class:`petalsim.solvers.scheme.GeneralizedAlpha`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

#: the linear solvers by name ("auto": PARDISO when installed, else SuperLU;
#: :mod:`petalsim.solvers.linalg`)
LINEAR_SOLVERS = ("auto", "superlu", "pardiso")


@dataclass(frozen=True)
class NewtonOptions:
    """Newton iteration settings.

    tol : increment tolerance relative to the coordinate scales (:mod:`petalsim.solvers.newton`).
    phi_tol : constraint residual tolerance, relative to each equation's scale (a length [m]
        for position equations, 1 for dimensionless ones).
    lam_rtol : multiplier increment tolerance, relative to the largest multiplier so far. The
        motion is converged by ``tol`` (whose increments carry the multipliers' effect on ``q``);
        this bounds the reported reactions' Newton error, far below the index-3 scheme's own
        multiplier error (the responses at 1e-4 against 1e-6: ``benchmarks/README.md``).
    max_iter : iterations per attempt (with old factors up to four times as many, as many as a
    factorization costs). refactor_rate : contraction rate above which the next step
    refactorizes while a factorization costs less than ten iterations (above that, at 0.5, and at
    0.8 beyond forty iterations: slow contraction is then cheaper than a factorization;
    :mod:`petalsim.solvers.reuse`).
    max_step_cuts : step halvings before giving up.
    projection : project the velocities on the velocity constraints after every step (mass
        metric; the accelerations are left as they are); ``None`` = only when ``rho_inf == 1``
        (:mod:`petalsim.solvers.consistent`).
    factorization_cost : the cost of a factorization in Newton iterations for the reuse
        decisions; ``None`` (default) measures both with the wall clock, so two runs are not the
        same bit for bit (the machine's load moves the decisions): they agree to the Newton
        tolerance while they take the same steps, and to the time-discretization error where a
        moved decision moves a step cut; a number (e.g. 30) makes every decision, and so the
        run, reproducible bit for bit at a given thread count (PARDISO then runs in its
        reproducible mode, at about twice the cost of a solve; other thread counts agree to
        round-off). ``None`` takes the number in the environment variable
        ``PETALSIM_FACTORIZATION_COST`` when it is set (:mod:`petalsim.solvers.reuse`).
    linear_solver : the sparse LU of the iteration matrix: ``"auto"`` (default: PARDISO when the
        optional ``petalsim[pardiso]`` is installed, else SuperLU), ``"superlu"`` or
        ``"pardiso"`` (:mod:`petalsim.solvers.linalg`). They agree to the Newton tolerance.
    corotate : solve with old factors in the bases of the shells rotated since the
        factorization (:mod:`petalsim.solvers.corotation`): far fewer factorizations
        when thin shells rotate. Only the iteration changes, not what it converges to.
    """

    tol: float = 1e-10
    phi_tol: float = 1e-12
    lam_rtol: float = 1e-4
    max_iter: int = 12
    refactor_rate: float = 0.2
    max_step_cuts: int = 10
    projection: bool | None = None
    factorization_cost: float | None = None
    linear_solver: str = "auto"
    corotate: bool = True

    def __post_init__(self):
        if self.linear_solver not in LINEAR_SOLVERS:
            raise InputError(f"newton.linear_solver: must be one of {', '.join(LINEAR_SOLVERS)}, "
                             f"got {self.linear_solver!r}")
        for name in ("tol", "phi_tol", "lam_rtol", "refactor_rate"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"newton.{name}: must be a positive number, got {v!r}")
        for name in ("max_iter", "max_step_cuts"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise InputError(f"newton.{name}: must be an integer >= 1, got {v!r}")
        if not isinstance(self.corotate, bool):
            raise InputError(f"newton.corotate: must be True or False, got {self.corotate!r}")
        if self.projection not in (None, True, False):
            raise InputError(f"newton.projection: must be None, True or False, got {self.projection!r}")
        c = self.factorization_cost
        if c is not None and not (isinstance(c, (int, float)) and not isinstance(c, bool)
                                  and math.isfinite(c) and c > 0):
            raise InputError(f"newton.factorization_cost: must be None or a positive number of "
                             f"iterations, got {c!r}")


@dataclass(frozen=True)
class StepControl:
    """Error-controlled step size (:mod:`petalsim.solvers.stepping`).

    tol : local error tolerance per step, relative to the coordinate scales (position
        coordinates: the model length [m]; dimensionless ones: 1), RMS over the coordinates.
    h_max : the largest step [s]; ``None``: no limit but the error estimate (steps may be longer
        than the output interval: the outputs are interpolated inside them).
    grow : the largest growth factor of the step at a change of its size.
    newton_fraction : the Newton iteration's increment and constraint tolerances in an
        error-controlled run, as a fraction of ``tol`` (where :class:`NewtonOptions`' are
        tighter): converging each step far below the error it is allowed to make costs
        iterations and buys nothing (DASSL's successor IDA, Hindmarsh et al. 2005, ACM TOMS
        31:363, stops Newton at 0.33 of the local error tolerance by default,
        ``IDASetNonlinConvCoef``; 1e-2 here, in the max norm; its effect on the deployments:
        ``docs/model.md``, Time integration). 0: the :class:`NewtonOptions` as given.
    """

    tol: float = 1e-6
    h_max: float | None = None
    grow: float = 2.0
    newton_fraction: float = 1e-2

    def __post_init__(self):
        if not (isinstance(self.tol, (int, float)) and math.isfinite(self.tol) and self.tol > 0):
            raise InputError(f"step_control.tol: must be a positive number, got {self.tol!r}")
        h = self.h_max
        if h is not None and not (isinstance(h, (int, float)) and math.isfinite(h) and h > 0):
            raise InputError(f"step_control.h_max: must be None or a positive time [s], got {h!r}")
        if not (isinstance(self.grow, (int, float)) and 1.0 < self.grow <= 10.0):
            raise InputError(f"step_control.grow: must be in (1, 10], got {self.grow!r}")
        f = self.newton_fraction
        if not (isinstance(f, (int, float)) and not isinstance(f, bool) and math.isfinite(f)
                and 0.0 <= f <= 0.1):
            raise InputError(f"step_control.newton_fraction: must be in [0, 0.1], got {f!r}")


def check_run_arguments(t_end, dt, output_every=1) -> tuple[float, float, int]:
    """Validated ``(t_end, dt, output_every)``; :class:`InputError` naming the bad one."""
    try:
        dt_f = float(dt)
    except (TypeError, ValueError):
        raise InputError(f"dt: expected a number, got {dt!r}") from None
    if not math.isfinite(dt_f) or dt_f <= 0:
        raise InputError(f"dt: must be > 0 [s], got {dt!r}")
    try:
        te = float(t_end)
    except (TypeError, ValueError):
        raise InputError(f"t_end: expected a number, got {t_end!r}") from None
    if not math.isfinite(te) or te < 0:
        raise InputError(f"t_end: must be >= 0 [s], got {t_end!r}")
    if isinstance(output_every, bool) or not isinstance(output_every, (int, np.integer)) or output_every < 1:
        raise InputError(f"output_every: must be an integer >= 1, got {output_every!r}")
    return te, dt_f, int(output_every)
