"""Step control: the fixed-step and the error-controlled drivers, and the rules they share
(:class:`Attempts`): a failed step is cut in half (up to ``NewtonOptions.max_step_cuts`` halvings
of ``dt``), and a step in which an event (a latch) was crossed is retaken ending at the crossing
(secant, up to :data:`MAX_RETAKES` times).

Fixed steps: the nominal step ``dt``, cut on failure and grown back (doubled) after four
converged sub-steps, as in scipy's ``radau.py``.

Error-controlled steps (``StepControl``): the local error estimate of the Newmark family's
leading term, ``h^3 |beta - 1/6| q^(3)`` (Zienkiewicz and Xie 1991 estimate it by
``h^2 (q''_{n+1} - q''_n)``), with ``q^(3)`` from the accelerations two steps apart,
``(q''_{n+1} - q''_{n-1}) / (h_n + h_{n-1})``: the index-3 scheme leaves a decaying alternation
in the accelerations (the multipliers' transient and unresolved high modes, what ``rho_inf``
damps), which cancels over two steps. The estimate is an RMS over the coordinates weighted by
``tol * coordinate_scale``; a step above the tolerance is retaken smaller. The size stays the
same from step to step unless the estimate asks otherwise (a new size costs a factorization);
steps end at ``t_end`` and at the problem's breakpoints, the last two before one of equal size;
the outputs every ``output_every dt`` are interpolated in the step that contains them
(:mod:`petalsim.solvers.dense_output`).
"""
from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass

import numpy as np

from .dense_output import interpolate_state
from .factor_check import SingularMatrixError
from .newton import StepFailure
from .record import State
from .status import Status

log = logging.getLogger(__name__)

#: retakes of a step ending at an event before it is accepted as it is
MAX_RETAKES = 20
#: the shortest retake, as a fraction of the step that crossed the event
MIN_RETAKE_FRACTION = 1e-3
#: converged sub-steps after a cut before a fixed step grows back
GROW_AFTER = 4


@dataclass
class Attempt:
    """A step attempt of size ``h``: the new state and the step's records, or the failure
    (``status``, ``reason``); ``event``: the fraction of the step at which an event was crossed."""

    h: float
    state: State | None = None
    iterations: int = 0
    factorizations: int = 0
    phi: np.ndarray | None = None
    status: Status | None = None
    reason: str = ""
    event: float | None = None

    @property
    def failed(self) -> bool:
        return self.status is not None


class Attempts:
    """Step attempts of one run with the cut and retake rules both drivers share."""

    def __init__(self, integ, dt: float):
        self.integ = integ
        self.h_min = dt / 2.0 ** integ.newton.max_step_cuts
        self.cuts = 0

    def _try(self, st: State, h: float) -> Attempt:
        integ = self.integ
        try:
            new, it, nf, phi = integ.step(st, h)
        except (StepFailure, SingularMatrixError) as exc:
            integ.stats["n_rejected"] += 1
            integ.iteration.invalidate()
            if isinstance(exc, StepFailure):
                return Attempt(h, status=exc.status, reason=exc.reason)
            return Attempt(h, status=Status.SINGULAR, reason=str(exc))
        return Attempt(h, new, it, nf, phi, event=integ.p.event_fraction(new.q))

    def take(self, st: State, h: float) -> Attempt:
        """A step from ``st`` of size ``h``, or the steps ending at the event it crossed."""
        res = self._try(st, h)
        for _ in range(MAX_RETAKES):
            if res.failed or res.event is None:
                return res
            res = self._try(st, max(res.event, MIN_RETAKE_FRACTION) * res.h)
        res.event = None                  # retaken often enough: accepted as it is
        return res

    def cut(self, st: State, failed: Attempt) -> float | None:
        """The step after ``failed``: half of it, or ``None`` when that is below the smallest."""
        self.cuts += 1
        h = 0.5 * failed.h
        log.info("t=%g: step h=%g failed (%s); cutting to %g", st.t, failed.h, failed.reason, h)
        return None if h < self.h_min else h

    def give_up(self, rec, st: State, failed: Attempt):
        """``(status, message, state)`` of a run that stops after too many cuts."""
        final = failed.status if failed.status in (Status.NONFINITE, Status.SINGULAR) else Status.NEWTON_FAILED
        msg = (f"{final.value} (stopped at t = {st.t:.6g} s after {self.cuts} step "
               f"cuts; last failure: {failed.reason})")
        if rec.time and rec.time[-1] != st.t:
            self.integ._record(rec, st)
        return final, msg, st


def fixed_steps(integ, rec, st: State, t_end: float, dt: float, output_every: int):
    """Steps of ``dt`` (cut on failure) to ``t_end``, every ``output_every``-th recorded:
    ``(status, message, last state)``."""
    attempts = Attempts(integ, dt)
    n_nominal = int(math.ceil(t_end / dt - 1e-9)) if t_end > 0 else 0
    h_cur, since_cut = dt, 0
    for k in range(n_nominal):
        t_target = min((k + 1) * dt, t_end)
        while t_target - st.t > 1e-12 * dt:
            h = min(h_cur, t_target - st.t)
            if t_target - (st.t + h) < 1e-9 * dt:
                h = t_target - st.t
            res = attempts.take(st, h)
            if res.failed:
                h_cur, since_cut = attempts.cut(st, res), 0
                if h_cur is None:
                    return attempts.give_up(rec, st, res)
                continue
            new = res.state
            if abs(new.t - t_target) < 1e-9 * dt:
                new.t = t_target
            st, failure = integ._accept(rec, new, res.h, res.iterations, res.factorizations, res.phi)
            if failure is not None:
                return failure[0], failure[1], st
            since_cut += 1
            if h_cur < dt and since_cut >= GROW_AFTER:
                h_cur, since_cut = min(dt, 2.0 * h_cur), 0
        if (k + 1) % output_every == 0 or k == n_nominal - 1:
            integ._record(rec, st)
    return Status.SUCCESS, Status.SUCCESS.value, st


def local_error(beta: float, st: State, new: State, h: float, inv_tol: np.ndarray) -> float:
    """The step's local error estimate in units of the tolerance (module docstring;
    ``inv_tol``: ``1 / (tol * coordinate_scale)``)."""
    if st.prev is None:
        jerk = (new.acc - st.acc) / h
    else:
        jerk = (new.acc - st.prev[1]) / (h + st.prev[0])
    e = (h ** 3 * abs(beta - 1.0 / 6.0)) * jerk * inv_tol
    return float(np.sqrt(np.mean(e * e))) if e.size else 0.0


def _next_stop(stops: list, t: float, eps: float) -> float:
    while stops[0] <= t + eps:
        stops.pop(0)
    return stops[0]


def _toward_stop(h: float, left: float, eps: float) -> float:
    """A step of at most ``h`` toward a stop ``left`` ahead: ending there, or half the way (two
    equal steps to the stop, not a step and a sliver)."""
    if h >= left - eps:
        return left
    return 0.5 * left if 2.0 * h > left else h


def adaptive_steps(integ, rec, st: State, t_end: float, dt: float, output_every: int):
    """Error-controlled steps to ``t_end`` with dense output every ``output_every dt``:
    ``(status, message, last state)``."""
    ctl = integ.control
    inv_tol = 1.0 / (ctl.tol * integ.scale)
    beta = integ.scheme.coefficients[3]
    H = dt * output_every
    h_max = ctl.h_max if ctl.h_max is not None else math.inf
    attempts = Attempts(integ, dt)
    eps = 1e-9 * dt
    stops = [float(b) for b in integ.p.breakpoints() if eps < b < t_end - eps] + [t_end]
    n_out = int(math.ceil(t_end / H - 1e-9)) if t_end > 0 else 0
    k_out = 1
    h_want, held, recent = min(dt, h_max), 0, []
    while t_end - st.t > 1e-12 * dt:
        stop = _next_stop(stops, st.t, eps)
        res = attempts.take(st, _toward_stop(min(h_want, h_max), stop - st.t, eps))
        if res.failed:
            # no growth for a few steps: the size that failed would fail again
            h_want, held = attempts.cut(st, res), GROW_AFTER
            if h_want is None:
                return attempts.give_up(rec, st, res)
            continue
        h, new = res.h, res.state
        err = local_error(beta, st, new, h, inv_tol)
        if err > 1.0 and h > attempts.h_min:
            integ.stats["n_rejected_error"] += 1
            h_want = h * max(0.2, 0.9 * err ** (-1.0 / 3.0))
            recent = []
            continue
        if abs(new.t - stop) < eps:
            new.t = stop
        prev = st
        st, failure = integ._accept(rec, new, h, res.iterations, res.factorizations, res.phi)
        while k_out <= n_out:
            t_out = min(k_out * H, t_end)
            if t_out > new.t + eps:
                break
            if abs(t_out - new.t) <= eps:
                integ._record(rec, dataclasses.replace(st, t=t_out))
            else:      # the solution's constraint violation: that of the step's two ends
                integ._record(rec, interpolate_state(prev, new, t_out), interpolated=True)
            k_out += 1
        if failure is not None:
            return failure[0], failure[1], st
        # grow only when the estimates of the last three steps leave room for half as much
        # again: a new step size costs a factorization, and the estimate alternates from step
        # to step with the scheme's decaying high-frequency response (a step shortened to reach
        # a stop keeps the size asked for)
        recent = (recent + [err])[-3:]
        worst = max(recent)
        grow = ctl.grow if worst == 0.0 else min(ctl.grow, 0.9 * worst ** (-1.0 / 3.0))
        if held > 0:
            held -= 1
        elif grow >= 1.5 and len(recent) == 3:
            h_want = min(max(h_want, h * grow), h_max)
            recent = []
    return Status.SUCCESS, Status.SUCCESS.value, st
