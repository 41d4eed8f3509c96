"""The iteration matrix ``[A11, s Phi_q^T; s Phi_q, D]`` of a compiled model (``A11 = c_m M +
c_c C_t + c_k K_t``), scattered with one ``np.bincount`` over index maps computed once
(:class:`~petalsim.mbs.pattern.SparsePattern`).

The blocks, in the order their values are given: the rigid bodies' 7x7 blocks, each shell's
mass and tangent patterns, the force elements' dense blocks, the hybrid bodies' dense blocks,
each constraint's Hessian, Jacobian and transposed Jacobian, and the multiplier diagonal ``D``
(one on the rows of switched-off constraints). A force element with ``has_jacobian = False`` (a
dead load: ``Q`` independent of ``q`` and ``q'``) adds no block. Tangents, constraint Hessians
and force-element Jacobians are evaluated only here.
"""
from __future__ import annotations

import numpy as np

from ..threads import run_balanced
from .pattern import SparsePattern


class IterationMatrix:
    """The pattern and values of the iteration matrix (see module docstring) of ``n``
    coordinates and the constraints of ``layout`` (switched by ``switches``)."""

    def __init__(self, n, g, group, shells, forces, hybrid, constraints, layout, switches):
        self.n, self.m, self.g = n, layout.m, g
        self.group, self.shells, self.forces, self.hybrid = group, shells, forces, hybrid
        self.constraints, self.layout, self.switches = constraints, layout, switches
        self._build_pattern()

    def _build_pattern(self):
        n, N = self.n, self.n + self.m
        blocks = []
        self._tangent_block = {}
        if self.group is not None:
            idx = self.group.idx
            blocks.append((np.repeat(idx, 7, axis=1), np.tile(idx, (1, 7))))
        for i, sh in enumerate(self.shells):
            o = sh.body.offset
            blocks.append((sh.M_rows + o, sh.M_cols + o))
            blocks.append((sh.K_rows + o, sh.K_cols + o))
            self._tangent_block[i] = len(blocks) - 1
        for f in self.forces:
            g = f.gdofs
            if getattr(f, "has_jacobian", True):
                blocks.append((np.repeat(g, len(g)), np.tile(g, len(g))))
        for b in self.hybrid:
            g = b.gdofs
            blocks.append((np.repeat(g, len(g)), np.tile(g, len(g))))
        for c, r in zip(self.constraints, self.layout.of):
            blocks.append((c.gdofs[c.hess_rows], c.gdofs[c.hess_cols]))
            blocks.append((n + r.grows, r.gcols))
            blocks.append((r.gcols, n + r.grows))
        blocks.append((n + np.arange(self.m), n + np.arange(self.m)))
        self.pattern = SparsePattern(N, blocks)

    def _tangent_values(self, i, K):
        """The values of shell ``i``'s tangent ``K`` in its block's order; a tangent with a new
        sparsity pattern is located in the matrix's pattern, or (new entries) the pattern is
        rebuilt with it."""
        sh = self.shells[i]
        if K.indptr.shape == sh.K_indptr.shape and np.array_equal(K.indptr, sh.K_indptr) \
                and np.array_equal(K.indices, sh.K_indices):
            return K.data
        coo = K.tocoo()
        o = sh.body.offset
        pos = self.pattern.locate(coo.row + o, coo.col + o)
        if pos is None:
            sh.K_rows, sh.K_cols = coo.row.astype(np.int64), coo.col.astype(np.int64)
            sh.K_indptr, sh.K_indices = K.indptr.copy(), K.indices.copy()
            self._build_pattern()
            return K.data
        self.pattern.set_map(self._tangent_block[i], pos)
        sh.K_indptr, sh.K_indices = K.indptr.copy(), K.indices.copy()
        return coo.data

    def _shell_tangents(self, q):
        """Every shell's elastic tangent, the shells spread over the threads by their size
        (the shells are disjoint, and the kernel releases the GIL)."""
        out = [None] * len(self.shells)

        def one(i):
            sh = self.shells[i]
            out[i] = sh.tangent(q[sh.sl])
        run_balanced(one, [sh.body.n for sh in self.shells])
        return out

    def __call__(self, t, q, v, a, lam, c_m, c_c, c_k, s):
        vals = []
        if self.group is not None:
            vals.append(self.group.iteration_blocks(q, v, a, c_m, c_c, c_k).ravel())
        tangents = self._shell_tangents(q) if (c_k != 0.0 or c_c != 0.0) else None
        for i, sh in enumerate(self.shells):
            vals.append(c_m * sh.M_data)
            if tangents is None:
                vals.append(np.zeros(sh.K_rows.size))
                continue
            vals.append((c_k + c_c * sh.beta) * self._tangent_values(i, tangents[i]))
        first_only = c_k == 0.0 and c_c == 0.0       # mass-only matrix: no tangents needed
        for f in self.forces:
            g = f.gdofs
            if not getattr(f, "has_jacobian", True):
                continue
            if first_only:
                vals.append(np.zeros(len(g) ** 2))
                continue
            _, Kt, Ct = f.evaluate(q[g], v[g], t, True)
            B = np.zeros((len(g), len(g)))
            if Kt is not None:
                B += c_k * Kt
            if Ct is not None:
                B += c_c * Ct
            vals.append(B.ravel())
        for b in self.hybrid:
            g = b.gdofs
            B = c_m * b.mass_matrix(q[g])
            if not first_only:
                Kt, Ct = b.tangents(q[g], v[g], a[g], self.g)
                B = B + c_k * Kt + c_c * Ct
            vals.append(B.ravel())
        diag = np.zeros(self.m)
        for c, r, on in zip(self.constraints, self.layout.of, self.switches.active):
            nh, nj = c.hess_rows.size, c.jac_rows.size
            if not on:
                vals += [np.zeros(nh), np.zeros(nj), np.zeros(nj)]
                diag[r.rows] = 1.0
                continue
            _, jd, hd = c.evaluate(q[c.gdofs], t, None if first_only else lam[r.rows])
            vals.append(c_k * hd if hd is not None and hd.size else np.zeros(nh))
            vals += [s * jd, s * jd]
        vals.append(diag)
        return self.pattern.assemble(vals)
