"""What the integrator records and returns: the :class:`State` of a step, the :class:`StepInfo`
passed to per-step callbacks, the :class:`Recorder` of a run's outputs and per-step records, and
the :class:`IntegrationRecord` it makes (the model's side: :mod:`petalsim.solvers.problem`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .status import Status


@dataclass
class State:
    t: float
    q: np.ndarray
    v: np.ndarray
    acc: np.ndarray          # physical acceleration q''
    a: np.ndarray            # generalized-alpha acceleration-like variable
    lam: np.ndarray
    prev: tuple | None = None    # (h, acc, lam) of the previous step, for the predictor


@dataclass(frozen=True)
class StepInfo:
    """What the integrator tells an ``on_output`` callback besides the state.

    ``step``: steps taken so far; ``newton_iterations``: Newton iterations of the last step (0 at
    t = 0); ``factorizations``: of the last step; ``h`` [s]: its size; ``stats``: the running
    counters (a copy: ``n_steps``, ``n_newton``, ``n_factorizations``, ``n_rejected``, ...);
    ``interpolated``: the state lies inside the last step (adaptive steps' dense output), and then
    ``constraint_violation`` is the solver's at the step's ends (else None)."""

    step: int
    newton_iterations: int
    factorizations: int
    h: float
    stats: dict
    interpolated: bool = False
    constraint_violation: float | None = None


@dataclass
class IntegrationRecord:
    """Raw output of :func:`integrate` (wrapped by :class:`petalsim.mbs.results.Results`)."""

    time: np.ndarray
    q: np.ndarray
    v: np.ndarray
    acc: np.ndarray
    lam: np.ndarray
    outputs: dict
    steps: dict
    stats: dict
    status: Status
    message: str
    final_state: State | None = None


class Recorder:
    """The outputs of the recorded states and the records of the accepted steps of one run.

    ``problem``: its ``output`` names the recorded quantities; ``keep_states=False`` stores no
    coordinate history (long runs that stream their outputs through ``on_output``);
    ``on_output(state, info)``: called at every recorded state, returns True to stop."""

    def __init__(self, problem, keep_states: bool = True, on_output=None):
        self.problem = problem
        self.keep = bool(keep_states)
        self.on_output = on_output
        self.time, self.q, self.v, self.acc, self.lam = [], [], [], [], []
        self.outputs: dict = {}
        self.st_t, self.st_h, self.st_it, self.st_phi, self.st_fact = [], [], [], [], []

    def book_step(self, t: float, h: float, iterations: int, factorizations: int,
                  violation: float) -> None:
        """The record of an accepted step."""
        self.st_t.append(t)
        self.st_h.append(h)
        self.st_it.append(iterations)
        self.st_fact.append(factorizations)
        self.st_phi.append(violation)

    def record(self, st: State, stats: dict, interpolated: bool = False) -> bool:
        """Record an output state; True when ``on_output`` asks to stop. An interpolated one
        (inside a step) reports as its ``constraint_violation`` the solver's, the larger of the
        step's two ends (the interpolant's own says nothing about the solution)."""
        phi_step = None
        if interpolated and self.st_phi:
            phi_step = float(max(self.st_phi[-2:]))
        self.time.append(st.t)
        if self.keep:
            self.q.append(st.q.copy())
            self.v.append(st.v.copy())
            self.acc.append(st.acc.copy())
            self.lam.append(st.lam.copy())
            out = self.problem.output(st.t, st.q, st.v, st.acc, st.lam)
            if phi_step is not None and "constraint_violation" in out:
                out["constraint_violation"] = phi_step
            for k, val in out.items():
                self.outputs.setdefault(k, []).append(val)
        if self.on_output is None:
            return False
        info = StepInfo(int(stats["n_steps"]), int(self.st_it[-1]) if self.st_it else 0,
                        int(self.st_fact[-1]) if self.st_fact else 0,
                        float(self.st_h[-1]) if self.st_h else 0.0, dict(stats),
                        interpolated, phi_step)
        return bool(self.on_output(st, info))

    def finish(self, n: int, m: int, stats: dict, status: Status, message: str,
               st: State | None) -> IntegrationRecord:
        """The run's :class:`IntegrationRecord` (``n`` coordinates, ``m`` multipliers)."""
        def arr(x, width):
            if not self.keep:
                return np.zeros((0, width))
            return np.array(x, dtype=float) if x else np.zeros((0, width))
        outputs = {k: np.array(v) for k, v in self.outputs.items()}
        steps = dict(time=np.array(self.st_t), h=np.array(self.st_h),
                     newton_iterations=np.array(self.st_it, dtype=int),
                     factorizations=np.array(self.st_fact, dtype=int),
                     constraint_violation=np.array(self.st_phi))
        return IntegrationRecord(np.array(self.time, dtype=float), arr(self.q, n), arr(self.v, n),
                                 arr(self.acc, n), arr(self.lam, m), outputs, steps, dict(stats),
                                 status, message, st)
