"""When modified Newton keeps its factors: a cost model of a factorization against an iteration.

The costs are running means of measured wall time, or with a ``factorization_cost`` counted
work (an iteration = 1, a factorization = that cost), which makes every decision, and so a run,
reproducible. The decisions:

- an attempt with old factors may take as many iterations as a factorization costs (up to
  ``4 max_iter``): slow contraction is then cheaper than refactorizing;
- the next step refactorizes when the contraction rate exceeded ``refactor_rate`` while a
  factorization costs at most ten iterations (beyond that at 0.5, beyond forty at 0.8), or when
  the iterations a fresh Jacobian would save (it needs about 2) cost more than a factorization,
  summed since the factorization for co-rotated factors (they stay usable for many steps);
- a failed attempt with old factors that cost more than a factorization makes the next 1, 3,
  7, ... 63 steps start with fresh factors (the backoff is reset by a step that converges on
  old ones).
"""
from __future__ import annotations

import os
import time
from typing import Callable

from ..errors import InputError

#: environment variable: a factorization's cost in iterations for runs whose
#: ``NewtonOptions.factorization_cost`` is ``None`` (counted work instead of measured time;
#: the test suite sets it, ``tests/conftest.py``)
COST_VARIABLE = "PETALSIM_FACTORIZATION_COST"

#: the longest run of steps that start with fresh factors after failures with old ones
MAX_FRESH_STEPS = 63


def default_factorization_cost() -> float | None:
    """:data:`COST_VARIABLE` as a positive number, or ``None`` when it is not set."""
    text = os.environ.get(COST_VARIABLE, "").strip()
    if not text:
        return None
    try:
        cost = float(text)
    except ValueError:
        cost = float("nan")
    if not (cost > 0.0 and cost < float("inf")):
        raise InputError(f"{COST_VARIABLE}: must be a positive number of iterations, got {text!r}")
    return cost


def smoothed(mean: float, sample: float) -> float:
    """Running mean with weight 0.3 on the new sample (the first sample as it is)."""
    return 0.7 * mean + 0.3 * sample if mean else sample


class ReuseCosts:
    """The costs of a factorization and of an iteration, and the reuse decisions they make.

    ``counts``: the integrator's counters (``n_newton``, ``n_factorizations``), read by the
    counted clock; ``factorization_cost``: counted work (``None``: ``clock``, wall time [s]).
    """

    def __init__(self, counts: dict, factorization_cost: float | None,
                 clock: Callable[[], float] = time.perf_counter):
        self._counts = counts
        self.factorization_cost = factorization_cost
        self._wall_clock = clock
        self.t_fact = 0.0        # running mean cost of a Jacobian + factorization
        self.t_iter = 0.0        # running mean cost of a residual + solve
        self.excess_iterations = 0
        self.fresh_steps = 0     # steps still to start with fresh factors
        self.fresh_backoff = 0

    @property
    def counted(self) -> bool:
        """True when the costs are counted work (the decisions reproducible)."""
        return self.factorization_cost is not None

    def now(self) -> float:
        """Wall time, or the work done so far in iterations."""
        c = self.factorization_cost
        if c is None:
            return self._wall_clock()
        return self._counts["n_newton"] + c * self._counts["n_factorizations"]

    def factorized(self, started: float) -> None:
        """Book a factorization begun at ``started`` (:meth:`now`); the excess restarts."""
        self.excess_iterations = 0
        self.t_fact = smoothed(self.t_fact, self.now() - started)

    def stepped(self, started: float, factorizations: int, iterations: int) -> None:
        """Book a step begun at ``started``: its cost less its factorizations', per iteration
        (plus one for the step's other work)."""
        t_it = (self.now() - started - factorizations * self.t_fact) / (max(1, iterations) + 1)
        self.t_iter = smoothed(self.t_iter, max(t_it, 0.0))

    def iteration_budget(self, max_iter: int) -> int:
        """Iterations an attempt with old factors may take."""
        if self.t_iter <= 0.0:
            return max_iter
        return max(max_iter, min(4 * max_iter, int(self.t_fact / self.t_iter)))

    def contraction_too_slow(self, max_rate: float, refactor_rate: float) -> bool:
        """True when a step's worst contraction rate asks for fresh factors."""
        cheap = self.t_fact <= 10.0 * self.t_iter
        hard = 0.5 if self.t_fact <= 40.0 * self.t_iter else 0.8
        return max_rate > max(refactor_rate, hard) or (cheap and max_rate > refactor_rate)

    def paid_for(self, iterations: int, corotated: bool) -> bool:
        """True when the iterations a fresh Jacobian would save cost more than a factorization:
        in this step, or with co-rotated factors summed over the steps since the factorization."""
        excess = max(0, iterations - 2)
        if corotated:
            self.excess_iterations += excess
            excess = self.excess_iterations
        return excess * self.t_iter > self.t_fact

    def take_fresh_step(self) -> bool:
        """True when this step starts with fresh factors (the backoff after failures)."""
        if self.fresh_steps <= 0:
            return False
        self.fresh_steps -= 1
        return True

    def reuse_failed(self, wasted: float) -> None:
        """An attempt with old factors failed after ``wasted`` (:meth:`now` units): when that cost
        more than a factorization, the next 1, 3, 7, ... steps start fresh."""
        self.fresh_backoff = min(2 * self.fresh_backoff + 1, MAX_FRESH_STEPS)
        if self.t_fact <= wasted:
            self.fresh_steps = self.fresh_backoff

    def reuse_succeeded(self) -> None:
        self.fresh_backoff = 0
