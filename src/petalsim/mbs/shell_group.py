"""The shells of a model in the residual and the iteration matrix: one :class:`ShellBlock` per
shell body (mass, gravity load, tangent pattern, elastic + Kelvin-Voigt forces in one kernel pass)
and the :class:`ShellGroup` that evaluates all of them in one stacked kernel call."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..elements._kirchhoff_numba import element_energy_kernel, states_energy_kernel
from ..elements.kirchhoff import KirchhoffShell, _numba_kernel
from ..threads import map_chunks
from ._shell_group_numba import mass_rows, scatter_residual


class StackingUnsupported(ValueError):
    """The shells cannot be stacked into one :class:`ShellGroup` (the message says why)."""


class ShellBlock:
    """One shell body: mass, gravity load, tangent pattern, and its forces for the residual.

    The structural damping is the element's Kelvin-Voigt damping ``beta K_mat(q) q'`` from the
    exact strain rates, computed in the same kernel pass as the elastic forces (one call per
    residual; it vanishes for rigid motions, so it conserves linear and angular momentum). The
    tangent is computed only when the iteration matrix is rebuilt; the damping enters that matrix
    as ``c_c beta K(q)``.
    """

    def __init__(self, body, g):
        self.body = body
        self.sl = slice(body.offset, body.offset + body.n)
        self.pos_idx = body.offset + body.position_dofs      # (n_nodes, 3) node positions
        self.M = body.M
        self.fg = body.M @ body.gravity_vector(g)
        self.beta = body.damping
        self.inv_scale = np.ones(body.n)
        f, K = body.element.internal_force_and_tangent(body.q_init)
        K = sp.csr_matrix(K)
        K.sum_duplicates()
        K.sort_indices()
        self.K_indptr, self.K_indices = K.indptr.copy(), K.indices.copy()
        coo = K.tocoo()
        self.K_rows, self.K_cols = coo.row.astype(np.int64), coo.col.astype(np.int64)
        Mc = self.M.tocoo()
        self.M_rows, self.M_cols = Mc.row.astype(np.int64), Mc.col.astype(np.int64)
        self.M_data = Mc.data.copy()
        self.force_noise = self._force_noise()

    def _force_noise(self) -> float:
        """Round-off level of the internal force [N]: the largest force component of the
        stress-free reference, as given and rigidly rotated and moved to the body's position
        (exactly zero in exact arithmetic; the membrane terms E h (r.r - R.R) leave ~1e-8 N)."""
        el, b = self.body.element, self.body
        q = np.asarray(b.q_ref, float)
        ax = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
        K = np.array([[0.0, -ax[2], ax[1]], [ax[2], 0.0, -ax[0]], [-ax[1], ax[0], 0.0]])
        R = np.eye(3) + np.sin(1.0) * K + (1.0 - np.cos(1.0)) * (K @ K)
        c = q.reshape(-1, 3) @ R.T
        pos = b.position_dofs[:, 0] // 3
        c[pos] += b.q_init[b.position_dofs].mean(axis=0)
        noise = [np.abs(el.internal_force(q)).max(), np.abs(el.internal_force(c.ravel())).max()]
        return float(max(noise))

    def set_length(self, L):
        self.inv_scale = np.where(self.body.is_position, 1.0 / L, 1.0)

    def force(self, q, v):
        """``f(q) + beta K_mat(q) v`` (elastic and damping forces, one kernel call)."""
        el = self.body.element
        if self.beta > 0:
            return np.asarray(el.internal_force(q, v, self.beta), float)
        return np.asarray(el.internal_force(q), float)

    def tangent(self, q):
        f, K = self.body.element.internal_force_and_tangent(q)
        K = sp.csr_matrix(K)
        K.sum_duplicates()
        K.sort_indices()
        return K


class ShellGroup:
    """All shells of a model in one compiled kernel call per residual.

    Each kernel call has a fixed overhead, which with many small shells dominates the residual
    (see benchmarks/README.md). The group stacks the elements of all shells (their shape
    rows, reference data, assumed-strain operators, ABD and damping coefficients) into one element
    set and calls the same kernel once: the same arithmetic, element by element, so the results
    equal the per-shell path to round-off (checked when the model is compiled; the per-shell path
    is used if they do not, and :class:`StackingUnsupported` says why shells do not stack).
    """

    def __init__(self, shells):
        self.shells = shells
        els = [sh.body.element for sh in shells]
        if not all(isinstance(el, KirchhoffShell) and el._backend == "numba" for el in els):
            raise StackingUnsupported("not all shells use the compiled KirchhoffShell kernel")
        if len({el.S.shape[1] for el in els}) != 1:
            raise StackingUnsupported("shells with different quadrature rules")
        self.kernel = _numba_kernel()
        self.idx = np.concatenate([sh.body.offset + np.arange(sh.body.n) for sh in shells]).astype(np.int64)
        N = self.idx.size
        self.N = N
        ncoef = [sh.body.n // 3 for sh in shells]
        co = np.concatenate([[0], np.cumsum(ncoef)])
        self.ecoef = np.ascontiguousarray(np.concatenate([el.ecoef + co[i] for i, el in enumerate(els)]))
        cat = lambda name: np.ascontiguousarray(np.concatenate([getattr(el, name) for el in els]))
        self.S, self.ST, self.wdA, self.Tm, self.A, self.B, self.P, self.abd = (
            cat(a) for a in ("S", "ST", "wdA", "Tm", "A", "B", "P", "_abd"))
        self.betas = np.concatenate([np.full(el.mesh.n_elements, sh.beta) for sh, el in zip(shells, els)])
        self.zero_betas = np.zeros_like(self.betas)
        self.element_shell = np.repeat(np.arange(len(shells)), [el.mesh.n_elements for el in els])
        self.edofs = (3 * self.ecoef[:, :, None] + np.arange(3)).reshape(-1)
        self.M = sp.block_diag([sh.M for sh in shells], format="csr")
        self.fg = np.concatenate([sh.fg for sh in shells])
        self._scatter0 = np.zeros((1, 1), dtype=els[0]._pattern.indices.dtype)
        self._data0 = np.zeros(0)
        # work arrays of add_residual (its element forces, M a and their scatter)
        self._fe = np.zeros((self.ecoef.shape[0], 36))
        self._Ma = np.zeros(N)
        self._f = np.zeros(N)
        self.Mhat = self._coefficient_mass()

    def _coefficient_mass(self):
        """``Mhat`` with ``M = Mhat (x) I_3`` (an ANCF mass matrix acts alike on the three
        components of every coefficient vector), checked entry by entry."""
        M = self.M
        Mhat = sp.csr_matrix(M[0::3, 0::3])
        Mhat.sort_indices()
        K = sp.csr_matrix(sp.kron(Mhat, sp.eye(3), format="csr"))
        K.sort_indices()
        if not (K.shape == M.shape and np.array_equal(K.indptr, M.indptr)
                and np.array_equal(K.indices, M.indices) and np.array_equal(K.data, M.data)):
            raise StackingUnsupported("the shells' mass matrix is not Mhat (x) I_3")
        return Mhat

    def forces(self, q, v):
        """``f(q) + beta K_mat(q) v`` of all shells, ``(N,)`` in the order of :attr:`idx`."""
        qc = np.ascontiguousarray(q[self.idx].reshape(-1, 3))
        vc = np.ascontiguousarray(v[self.idx].reshape(-1, 3))
        betas = self.betas if np.any(vc) else self.zero_betas
        fe = np.zeros((self.ecoef.shape[0], 36))

        def chunk(a, b):               # elements a..b-1; the kernel releases the GIL
            self.kernel(qc, vc, betas[a:b], 1.0, self.ecoef[a:b], self.S[a:b], self.ST[a:b], self.wdA[a:b],
                        self.Tm[a:b], self.A[a:b], self.B[a:b], self.P[a:b], self.abd[a:b], False,
                        fe[a:b], self._data0, self._scatter0)
        map_chunks(chunk, fe.shape[0])
        return np.bincount(self.edofs, weights=fe.ravel(), minlength=self.N)

    def strain_energies(self, q) -> np.ndarray:
        """Each shell's strain energy [J], ``(n_shells,)``: the stacked elements' energies in
        chunks on the threads, summed by shell (one compiled call per chunk instead of one per
        shell)."""
        qc = np.ascontiguousarray(q[self.idx].reshape(-1, 3))
        out = np.empty(self.ecoef.shape[0])

        def chunk(a, b):               # elements a..b-1; the kernel releases the GIL
            element_energy_kernel(qc, self.ecoef[a:b], self.S[a:b], self.wdA[a:b], self.Tm[a:b],
                                  self.A[a:b], self.B[a:b], self.P[a:b], self.abd[a:b], out[a:b])
        map_chunks(chunk, out.size)
        return np.bincount(self.element_shell, weights=out, minlength=len(self.shells))

    def strain_energies_of_states(self, Q) -> np.ndarray:
        """:meth:`strain_energies` of each row of ``Q (n_states, n)``, ``(n_states, n_shells)``:
        the states split over the threads (a batch of outputs: one call per thread instead of
        one per state and thread, so the threads' hand-over is paid once per batch)."""
        Q = np.asarray(Q, dtype=float)
        QC = np.ascontiguousarray(Q[:, self.idx].reshape(Q.shape[0], -1, 3))
        out = np.empty((Q.shape[0], self.ecoef.shape[0]))

        def chunk(a, b):               # states a..b-1; the kernel releases the GIL
            states_energy_kernel(QC[a:b], self.ecoef, self.S, self.wdA, self.Tm, self.A, self.B,
                                 self.P, self.abd, out[a:b])
        map_chunks(chunk, Q.shape[0], min_chunk=1)
        U = np.zeros((Q.shape[0], len(self.shells)))
        for k in range(len(self.shells)):
            U[:, k] = out[:, self.element_shell == k].sum(axis=1)
        return U

    def residual_part(self, q, v, a):
        """``M a + f + f_d - f_g`` of all shells, ``(N,)`` in the order of :attr:`idx`."""
        return self.M @ a[self.idx] + self.forces(q, v) - self.fg

    def mass_times(self, x) -> np.ndarray:
        """``M x`` for ``x (N,)`` in the order of :attr:`idx` (through ``Mhat``: one compiled
        pass, bit-identical to ``M @ x``)."""
        Mh = self.Mhat
        out = np.empty(self.N)
        mass_rows(Mh.indptr, Mh.indices, Mh.data, np.ascontiguousarray(x).reshape(-1, 3), 0,
                  Mh.shape[0], out.reshape(-1, 3))
        return out

    def add_residual(self, q, v, a, r):
        """``r[idx] += M a + f + f_d - f_g`` (:meth:`residual_part`, bit-identical): each thread
        takes a chunk of the elements through the kernel and the matching share of the mass
        matrix's rows, then one compiled pass scatters the element forces into ``r``."""
        qc = np.ascontiguousarray(q[self.idx].reshape(-1, 3))
        vc = np.ascontiguousarray(v[self.idx].reshape(-1, 3))
        betas = self.betas if vc.any() else self.zero_betas
        n_el = self.ecoef.shape[0]
        ac = np.ascontiguousarray(a[self.idx].reshape(-1, 3))
        fe = self._fe
        Ma = self._Ma
        Ma3 = Ma.reshape(-1, 3)
        Mh, idx, n_c = self.Mhat, self.idx, self.Mhat.shape[0]

        def chunk(e0, e1):             # elements e0..e1-1 and their share of M's node rows
            fe[e0:e1] = 0.0            # (the kernel adds into its output)
            self.kernel(qc, vc, betas[e0:e1], 1.0, self.ecoef[e0:e1], self.S[e0:e1], self.ST[e0:e1],
                        self.wdA[e0:e1], self.Tm[e0:e1], self.A[e0:e1], self.B[e0:e1], self.P[e0:e1],
                        self.abd[e0:e1], False, fe[e0:e1], self._data0, self._scatter0)
            mass_rows(Mh.indptr, Mh.indices, Mh.data, ac, (e0 * n_c) // n_el, (e1 * n_c) // n_el, Ma3)
        map_chunks(chunk, n_el)
        scatter_residual(r, idx, self.edofs, fe.reshape(-1), Ma, self.fg, self._f)
