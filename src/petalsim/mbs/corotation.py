"""The hooks of the integrator's co-rotated Newton factors: where the shells' nodes are, how
far each shell turned since the factorization, and which coordinates a common translation moves.

Between factorizations of the Newton matrix the integrator rotates the old factors' shell blocks
by each shell's rigid rotation since then (:meth:`ShellCorotation.corotations`, a least-squares
fit of the node positions, Kabsch 1976), so that factors of a turned shell stay a good
preconditioner of its matrix.
"""
from __future__ import annotations

import numpy as np

from ._corotation_numba import rigid_rotations_kernel


class ShellCorotation:
    """The co-rotation data of ``shells`` (:class:`~petalsim.mbs.shell_group.ShellBlock`) and the
    rigid ``group`` (or None)."""

    def __init__(self, shells, group):
        self.shells, self.group = shells, group
        rows = [sh.pos_idx for sh in shells]
        self._rows = np.concatenate(rows).astype(np.int64) if shells else np.zeros((0, 3), np.int64)
        self._start = np.concatenate([[0], np.cumsum([len(r) for r in rows])]).astype(np.int64)

    def reference(self, q):
        """The shells' node positions, stacked ``(n_nodes, 3)``, at ``q`` (where the Newton
        matrix was factorized), for :meth:`corotations`; ``None`` without shells."""
        if not self.shells:
            return None
        return q[self._rows]

    def translation_rows(self) -> np.ndarray:
        """``(3, n_pos)`` coordinates that a common translation along x, y, z moves by one (every
        node position of the shells, the positions of the rigid bodies and hybrid bodies'
        frames)."""
        cols = [sh.pos_idx for sh in self.shells]
        if self.group is not None:
            cols.append(self.group.ir)
        return np.concatenate(cols, axis=0).T.copy() if cols else np.zeros((3, 0), np.int64)

    def corotations(self, q, ref):
        """``[(sl, R (3, 3))]``: each shell's coordinates (a slice of 3-vectors: positions and
        slopes) and the rotation of its nodes from ``ref`` to ``q``."""
        R = np.empty((len(self.shells), 3, 3))
        rigid_rotations_kernel(ref, q[self._rows], self._start, R)
        return [(sh.sl, R[i]) for i, sh in enumerate(self.shells)]
