"""Which constraints act, and the events that change it: a spring's release latch lets go at its
start time, a latch locks its joint when the angle reaches the stop.

The compiled model owns this state (:class:`ConstraintSwitches`); the constraint objects keep
only their initial state (:attr:`Constraint.initially_active`), so several compiled models of one
system, or a linearization with a chosen set of constraints (:meth:`ConstraintSwitches.set`),
never share it.
"""
from __future__ import annotations

import numpy as np

from .forces import TorsionalSpringDamper


class ConstraintSwitches:
    """``active (n_constraints,)`` of ``constraints`` (in row order), ``version`` counting its
    changes; the latches and releases of ``forces`` (:class:`TorsionalSpringDamper`)."""

    def __init__(self, constraints, layout, forces):
        self.constraints, self.layout = constraints, layout
        self.active = np.array([c.initially_active for c in constraints], dtype=bool)
        self.version = 0
        self.latches = [f for f in forces if isinstance(f, TorsionalSpringDamper) and f.lock is not None]
        self.releases = [f for f in forces if isinstance(f, TorsionalSpringDamper) and f.hold is not None]
        self._inactive = (None, None)

    def is_active(self, constraint) -> bool:
        return bool(self.active[self.layout.index(constraint)])

    def set(self, constraint, active: bool):
        """Switch ``constraint`` on or off."""
        i = self.layout.index(constraint)
        if self.active[i] != bool(active):
            self.active[i] = bool(active)
            self.version += 1

    def inactive_rows(self) -> np.ndarray:
        """``(m,)`` True on the rows of switched-off constraints."""
        version, mask = self._inactive
        if version != self.version:
            mask = np.zeros(self.layout.m, dtype=bool)
            for r, on in zip(self.layout.of, self.active):
                if not on:
                    mask[r.rows] = True
            self._inactive = (self.version, mask)
        return mask.copy()

    def after_step(self, t, q) -> bool:
        """At an accepted state: let the held joints go whose start time is reached, lock the
        latches whose stop is reached or crossed; True if any constraint switched (the
        integrator then restarts from a consistent state)."""
        restart = False
        for f in self.releases:
            if self.is_active(f.hold) and f.releases_at(t):
                self.set(f.hold, False)
                restart = True
        for f in self.latches:
            if not self.is_active(f.lock) and f.latch_reached(q[f.gdofs]):
                self.set(f.lock, True)
                restart = True
        return restart

    def event_fraction(self, q):
        """Smallest fraction of the last step at which an open latch's stop was crossed, or None."""
        fr = [f.crossing_fraction(q[f.gdofs]) for f in self.latches if not self.is_active(f.lock)]
        fr = [x for x in fr if x is not None]
        return min(fr) if fr else None


def breakpoints(angle_constraints, forces) -> np.ndarray:
    """Sorted times [s] where a drive or a spring's release is not smooth (servo laws' starts,
    ends and knots; releases and the ends of their ramps)."""
    times = [b for c in angle_constraints for b in getattr(c, "breakpoints", ())]
    times += [b for f in forces for b in getattr(f, "breakpoints", ())]
    return np.unique(np.asarray(times, dtype=float))
