"""What the integrator works on and what it returns: the :class:`Problem` protocol, the
:class:`State` of a step, the :class:`StepInfo` passed to per-step callbacks and the
:class:`IntegrationRecord` of a run.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from .status import Status


class Problem(Protocol):
    """What the integrator needs of a model (implemented by :class:`petalsim.mbs.System`)."""

    n: int
    m: int
    coordinate_scale: np.ndarray     # (n,)
    constraint_scale: np.ndarray     # (m,)
    mass_scale: float

    def residual(self, t, q, v, a, lam) -> tuple[np.ndarray, np.ndarray]: ...
    def constraint_residual(self, t, q) -> np.ndarray: ...
    def iteration_matrix(self, t, q, v, a, lam, c_m, c_c, c_k, s): ...
    def constraint_rates(self, t, q, v) -> np.ndarray: ...
    def constraint_phi_t(self, t) -> np.ndarray: ...
    def constraint_gamma(self, t, q, v) -> np.ndarray: ...
    def inactive_rows(self) -> np.ndarray: ...
    def after_step(self, t, q, v, a, lam) -> bool: ...
    def output(self, t, q, v, a, lam) -> dict: ...
    def constraint_violation(self, phi) -> float: ...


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


@dataclass
class _Buffers:
    time: list = field(default_factory=list)
    q: list = field(default_factory=list)
    v: list = field(default_factory=list)
    acc: list = field(default_factory=list)
    lam: list = field(default_factory=list)
    outputs: dict = field(default_factory=dict)
    st_t: list = field(default_factory=list)
    st_h: list = field(default_factory=list)
    st_it: list = field(default_factory=list)
    st_phi: list = field(default_factory=list)
    st_fact: list = field(default_factory=list)
