"""What the integrator needs of a model: :class:`Problem`, a base class whose required methods
raise :class:`NotImplementedError` and whose optional hooks have defaults that switch the
feature off (:class:`petalsim.mbs.assembly.Assembly` implements all of them)."""
from __future__ import annotations

import numpy as np


class Problem:
    """The equations ``M(q) q'' + Phi_q^T lambda = Q(q, q', t)``, ``Phi(q, t) = 0`` of a model
    in ``n`` coordinates and ``m`` constraint rows, and what the integrator asks about them.

    Attributes: ``n``, ``m``; ``coordinate_scale (n,)`` (a length [m] for position coordinates,
    1 for dimensionless ones); ``constraint_scale (m,)`` (the same for each constraint row);
    ``mass_scale`` (the scale ``s`` of the constraint rows in the iteration matrix);
    :attr:`newton_scale` and :attr:`force_noise` (defaults below).
    """

    n: int
    m: int
    coordinate_scale: np.ndarray
    constraint_scale: np.ndarray
    mass_scale: float
    #: round-off level of the force residual [N]: the integrator's floor of the multiplier test
    #: is ten times this (0: none)
    force_noise: float = 0.0
    _newton_weights: np.ndarray | None = None

    @property
    def newton_scale(self) -> np.ndarray:
        """The Newton increment's weights ``(n,)``: :attr:`coordinate_scale` unless the problem
        assigns its own (an ANCF shell's slopes, :mod:`petalsim.mbs.assembly`)."""
        return self.coordinate_scale if self._newton_weights is None else self._newton_weights

    @newton_scale.setter
    def newton_scale(self, weights: np.ndarray) -> None:
        self._newton_weights = weights

    # ------------------------------------------------------------------ required
    def residual(self, t, q, v, a, lam) -> tuple[np.ndarray, np.ndarray]:
        """``(r (n,), phi (m,))``: the equations of motion's residual and the constraints."""
        raise NotImplementedError

    def constraint_residual(self, t, q) -> np.ndarray:
        """``Phi(q, t)`` ``(m,)`` alone (no forces)."""
        raise NotImplementedError

    def iteration_matrix(self, t, q, v, a, lam, c_m, c_c, c_k, s):
        """The sparse ``[c_m M + c_c C_t + c_k K_t, s Phi_q^T; s Phi_q, D]``."""
        raise NotImplementedError

    def constraint_rates(self, t, q, v) -> np.ndarray:
        """``Phi_q v + Phi_t`` ``(m,)``."""
        raise NotImplementedError

    def constraint_phi_t(self, t) -> np.ndarray:
        """``Phi_t`` ``(m,)``."""
        raise NotImplementedError

    def constraint_gamma(self, t, q, v) -> np.ndarray:
        """The acceleration constraints' right-hand side ``gamma`` ``(m,)``:
        ``Phi_q q'' = gamma``."""
        raise NotImplementedError

    def inactive_rows(self) -> np.ndarray:
        """``(m,)`` bool: the constraint rows switched off (their multipliers are driven to 0)."""
        raise NotImplementedError

    def constraint_violation(self, phi) -> float:
        """One number for the constraint residual ``phi`` [m] (recorded per step)."""
        raise NotImplementedError

    # ------------------------------------------------------------------ optional, with defaults
    def after_step(self, t, q, v, a, lam) -> bool:
        """Called after every accepted step; True asks for a restart (consistent accelerations
        and multipliers after a constraint switch). Default: nothing to do."""
        return False

    def output(self, t, q, v, a, lam) -> dict:
        """The named outputs of a recorded state. Default: none."""
        return {}

    def breakpoints(self) -> np.ndarray:
        """Times [s] where the forcing is not smooth: error-controlled steps end there.
        Default: none."""
        return np.zeros(0)

    def event_fraction(self, q) -> float | None:
        """The fraction of the last step at which an event (a latch) was crossed, or ``None``:
        the step is then retaken ending there. Default: no events."""
        return None

    def corotation_reference(self, q):
        """What :meth:`corotations` needs of the configuration ``q`` the Newton matrix was
        factorized at, or ``None`` when the model has no bodies to co-rotate (the default)."""
        return None

    def corotations(self, q, ref) -> list:
        """``[(slice, R (3, 3))]``: blocks of 3-vector coordinates and their rotation from
        ``ref`` to ``q``. Default: none."""
        return []

    def translation_rows(self) -> np.ndarray | None:
        """``(3, n_pos)``: the coordinates a common translation along x, y, z moves by one, or
        ``None`` (the default) when there are none; then :meth:`momenta` is not needed."""
        return None

    def momenta(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        """Linear and angular momentum ``(P, L)`` (needed with :meth:`translation_rows`)."""
        raise NotImplementedError

    def linear_momentum(self, q, v) -> np.ndarray:
        """Total linear momentum: by default the first of :meth:`momenta`."""
        return self.momenta(q, v)[0]
