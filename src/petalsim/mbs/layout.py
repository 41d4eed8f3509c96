"""Where things sit in a system's vectors: the coordinates of each body and the multiplier rows
of each constraint.

The constraint rows follow one order, the same before and after compiling: the Euler-parameter
normalization of the rigid bodies (one row per body, when there are rigid bodies), then the
constraints in the order they were added (joints, servos, fixes, attachments), then the switched
constraints of the torsional spring-dampers (each spring's latch, then its release latch).
:class:`RowLayout` is the compiled form an :class:`~petalsim.mbs.assembly.Assembly` owns;
:class:`SystemLayout` the handles' view of it that :class:`~petalsim.mbs.results.Results` reads.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .forces import TorsionalSpringDamper


@dataclass(frozen=True)
class SystemLayout:
    """Index maps of a system, keyed by handle index: ``bodies`` -> (kind, coordinate offset,
    count), ``joints`` -> position among the joints, ``joint_rows`` and ``constraint_rows`` ->
    (first multiplier row, count)."""
    bodies: dict
    joints: dict
    joint_rows: dict
    constraint_rows: dict


def switched_constraints(forces) -> list:
    """The constraints the force elements switch on and off (a spring's latch and release
    latch), in row order."""
    out = []
    for f in forces:
        if isinstance(f, TorsionalSpringDamper):
            out += [c for c in (f.lock, f.hold) if c is not None]
    return out


def row_starts(constraints, first_row: int = 0) -> np.ndarray:
    """First multiplier row of each constraint, stacked in the given order from ``first_row``,
    and one past the last ``(len + 1,)``."""
    return first_row + np.concatenate([[0], np.cumsum([c.m for c in constraints])]).astype(np.int64)


@dataclass(frozen=True)
class ConstraintRows:
    """One constraint's place in the compiled equations: its multiplier rows ``rows``
    (``row0`` the first), the global rows ``grows`` and columns ``gcols`` of its Jacobian
    entries (in :attr:`Constraint.jac_rows` order), and where those entries sit in the stacked
    Jacobian data ``jac`` (a slice of :attr:`RowLayout.jac_rows`)."""
    row0: int
    rows: slice
    grows: np.ndarray
    gcols: np.ndarray
    jac: slice


class RowLayout:
    """The rows of a list of constraints (see module docstring) and their stacked Jacobian
    entries: ``of[i]`` the :class:`ConstraintRows` of ``constraints[i]``, ``m`` rows in all,
    ``jac_rows``/``jac_cols`` the global row and column of every Jacobian entry."""

    def __init__(self, constraints):
        starts = row_starts(constraints)
        sizes = [c.jac_rows.size for c in constraints]
        jstarts = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.of = []
        for c, r0, r1, j0, j1 in zip(constraints, starts[:-1], starts[1:], jstarts[:-1], jstarts[1:]):
            r0 = int(r0)
            self.of.append(ConstraintRows(r0, slice(r0, int(r1)), r0 + c.jac_rows, c.gdofs[c.jac_cols],
                                          slice(int(j0), int(j1))))
        self.m = int(starts[-1])
        self._index = {id(c): i for i, c in enumerate(constraints)}
        if constraints:
            self.jac_rows = np.concatenate([r.grows for r in self.of]).astype(np.int64)
            self.jac_cols = np.concatenate([r.gcols for r in self.of]).astype(np.int64)
        else:
            self.jac_rows = self.jac_cols = np.zeros(0, np.int64)

    def index(self, constraint) -> int:
        """Position of ``constraint`` in the list the layout was built from."""
        return self._index[id(constraint)]

    def rows_of(self, constraint) -> ConstraintRows:
        return self.of[self._index[id(constraint)]]

    def owner(self, row: int) -> int:
        """Index of the constraint that multiplier row ``row`` belongs to."""
        for i, r in enumerate(self.of):
            if r.row0 <= row < r.rows.stop:
                return i
        raise IndexError(row)


def system_layout(system, row0_of) -> SystemLayout:
    """The :class:`SystemLayout` of ``system`` with ``row0_of(constraint)`` the first
    multiplier row of each joint and constraint."""
    return SystemLayout(
        bodies={h.index: (b.kind, b.offset, b.n) for h, b in zip(system._handles, system._bodies)},
        joints={h.index: i for i, (h, _) in enumerate(system._joints)},
        joint_rows={h.index: (row0_of(j), j.m) for h, j in system._joints},
        constraint_rows={h.index: (row0_of(c), c.m) for h, c in system._chandles})
