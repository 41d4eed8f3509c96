"""The generalized-alpha scheme of Arnold and Bruls (2007, Multibody Syst Dyn 18:185-202) with
the Chung-Hulbert parameters of the spectral radius ``rho_inf`` at infinite frequency::

    alpha_m = (2 rho - 1) / (rho + 1),  alpha_f = rho / (rho + 1),
    gamma = 1/2 + alpha_f - alpha_m,     beta = (gamma + 1/2)^2 / 4
    q_{n+1} = q_n + h v_n + h^2 (1/2 - beta) a_n + h^2 beta a_{n+1}
    v_{n+1} = v_n + h (1 - gamma) a_n + h gamma a_{n+1}
    (1 - alpha_m) a_{n+1} + alpha_m a_n = (1 - alpha_f) q''_{n+1} + alpha_f q''_n

with the equations of motion and the position constraints enforced at ``t_{n+1}``. A Newton
increment ``dq`` moves ``v`` by ``gamma' dq`` and ``q''`` by ``beta' dq``
(:meth:`GeneralizedAlpha.newton_coefficients`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InputError
from .record import State


@dataclass(frozen=True)
class GeneralizedAlpha:
    """Scheme parameters from the spectral radius at infinite frequency ``rho_inf`` in [0, 1]."""

    rho_inf: float = 0.9

    def __post_init__(self):
        r = self.rho_inf
        if not (isinstance(r, (int, float)) and math.isfinite(r) and 0.0 <= r <= 1.0):
            raise InputError(f"rho_inf: must be in [0, 1], got {r!r}")

    @property
    def coefficients(self) -> tuple[float, float, float, float]:
        """``(alpha_m, alpha_f, gamma, beta)``."""
        r = float(self.rho_inf)
        am = (2.0 * r - 1.0) / (r + 1.0)
        af = r / (r + 1.0)
        g = 0.5 + af - am
        return am, af, g, 0.25 * (g + 0.5) ** 2

    def newton_coefficients(self, h: float) -> tuple[float, float, float]:
        """``(beta', gamma', c)`` of a step ``h``: ``dq'' = beta' dq``, ``dv = gamma' dq`` and
        the factor ``c = 1 / beta'`` of the equation rows (Bottasso, Bauchau and Cardona 2007)."""
        am, af, g, b = self.coefficients
        beta_p = (1.0 - am) / (h * h * b * (1.0 - af))
        gamma_p = g / (h * b)
        return beta_p, gamma_p, 1.0 / beta_p

    def alpha_acceleration(self, acc, st: State):
        """The scheme's ``a_{n+1}`` from ``q''_{n+1} = acc`` and the step's start ``st``."""
        am, af, _, _ = self.coefficients
        return ((1.0 - af) * acc + af * st.acc - am * st.a) / (1.0 - am)

    def predict(self, st: State, h: float):
        """The Newton iteration's start ``(q, v, q'', lambda)`` at ``t + h``: ``q''`` and
        ``lambda`` extrapolated linearly from the last two steps (held on the first), ``q`` and
        ``v`` from the update formulas."""
        _, _, g, b = self.coefficients
        if st.prev is not None:
            hp, acc_p, lam_p = st.prev
            acc = st.acc + (h / hp) * (st.acc - acc_p)
            lam = st.lam + (h / hp) * (st.lam - lam_p)
        else:
            acc = st.acc.copy()
            lam = st.lam.copy()
        a1 = self.alpha_acceleration(acc, st)
        v = st.v + h * ((1.0 - g) * st.a + g * a1)
        q = st.q + h * st.v + h * h * ((0.5 - b) * st.a + b * a1)
        return q, v, acc, lam

    def start_shift(self, h: float) -> float:
        """``(alpha_m - alpha_f) h``: the scheme's ``a_0`` approximates ``q''`` there
        (Arnold and Bruls 2007)."""
        am, af, _, _ = self.coefficients
        return (am - af) * h
