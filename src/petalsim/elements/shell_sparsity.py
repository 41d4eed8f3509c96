"""Sparsity of the ANCF shell's tangent: the CSR pattern on the node graph, the map from element
entries into its data, and the element parts a tangent is added up in."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

#: elements per part of a tangent (each part adds into its own copy of the matrix entries), at most
#: TANGENT_MAX_PARTS parts
TANGENT_PART = 128
TANGENT_MAX_PARTS = 4


def tangent_parts(n_el: int) -> np.ndarray:
    """Element bounds of the parts of a tangent evaluation: a function of the element count only,
    so that the tangent has the same bits on any number of threads."""
    k = max(1, min(TANGENT_MAX_PARTS, n_el // TANGENT_PART))
    return np.array([round(i * n_el / k) for i in range(k + 1)], dtype=np.int64)


@dataclass(frozen=True)
class CsrPattern:
    """Sparsity pattern of the tangent and the maps from element entries into its data."""

    indices: np.ndarray  # (nnz,) CSR column indices (sorted within rows)
    indptr: np.ndarray   # (n_dof + 1,)
    nnz: int
    scatter: np.ndarray  # (n_el, 1296) data position of element entry (i, j), edofs order

    def matrix(self, data: np.ndarray) -> sp.csr_matrix:
        """The CSR matrix with entries ``data (nnz,)``."""
        n = len(self.indptr) - 1
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(n, n))

    def assemble(self, element_matrices: np.ndarray) -> sp.csr_matrix:
        """CSR matrix from element matrices ``(n_el, 1296)`` in edofs order."""
        data = np.bincount(self.scatter.ravel(), weights=element_matrices.ravel(), minlength=self.nnz)
        return self.matrix(data)


def csr_pattern(quads: np.ndarray, n_nodes: int) -> CsrPattern:
    """CSR pattern of the tangent of 9-dof nodes joined by ``quads (n_el, 4)`` and the element
    scatter map, built on the node graph (4 x 4 node pairs per element, each a dense 9 x 9 dof
    block): the sort is over 16, not 1296, entries per element. Same pattern (sorted, no
    duplicates) as the COO -> CSR of the element matrices."""
    nn = n_nodes
    keys = (quads[:, :, None].astype(np.int64) * nn + quads[:, None, :]).ravel()
    uniq, ninv = np.unique(keys, return_inverse=True)
    I, J = uniq // nn, uniq % nn
    deg = np.bincount(I, minlength=nn)
    nptr = np.concatenate([[0], np.cumsum(deg)])
    nnz = 81 * uniq.size
    itype = np.int32 if nnz < 2**31 - 1 else np.int64
    s9 = np.arange(9)
    # dof row 9 I + s starts at 81 nptr[I] + 9 deg[I] s; node pair (I, J), J the p-th neighbour
    # of I, occupies columns 9 p .. 9 p + 8 of each of those rows
    base = (81 * nptr[I] + 9 * (np.arange(uniq.size) - nptr[I])).astype(itype)
    stride = (9 * deg).astype(itype)
    indptr = np.empty(9 * nn + 1, dtype=itype)
    indptr[:-1] = (81 * nptr[:-1, None] + stride[:, None] * s9).ravel()
    indptr[-1] = nnz
    pos = base[:, None, None] + stride[I][:, None, None] * s9[:, None] + s9
    indices = np.empty(nnz, dtype=itype)
    indices[pos.ravel()] = np.broadcast_to((9 * J).astype(itype)[:, None, None] + s9, pos.shape).ravel()
    # element entry (9 a + s, 9 b + t) in edofs order (edofs = 9 node + 3 kind + component)
    n_el = quads.shape[0]
    scatter = (base[ninv.reshape(n_el, 4, 4)][:, :, None, :, None]
               + (stride[quads][:, :, None] * s9.astype(itype))[:, :, :, None, None]
               + s9.astype(itype))
    return CsrPattern(indices, indptr, nnz, np.ascontiguousarray(scatter.reshape(n_el, 1296)))
