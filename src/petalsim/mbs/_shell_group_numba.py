"""Numba kernels of :meth:`petalsim.mbs.shell_group.ShellGroup.add_residual`: the shells' mass
matrix times the accelerations on a range of its node rows, and the scatter of the element forces and
the inertial and gravity terms into the model's residual. They do in compiled loops, one pass
without temporaries, what SciPy's product, ``np.bincount`` and three indexed updates would do in
a pass each, with the same arithmetic in the same order, so the residual is bit-identical to
that form."""
from __future__ import annotations

from numba import njit


@njit(cache=True, fastmath=False, nogil=True)
def mass_rows(indptr, indices, data, a3, row0, row1, out3):  # pragma: no cover - compiled
    """``out3[i] = sum_j Mhat[i, j] a3[j]`` (3-vectors) for the rows ``row0 <= i < row1`` of the
    CSR ``Mhat``: the ANCF mass matrix ``M = Mhat (x) I_3`` times the accelerations' coefficient
    vectors, one pass over ``Mhat``'s entries for all three components (a ninth of ``M``'s
    entries and indices; the sums in ``M``'s own row order)."""
    for i in range(row0, row1):
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            m = data[p]
            j = indices[p]
            s0 += m * a3[j, 0]
            s1 += m * a3[j, 1]
            s2 += m * a3[j, 2]
        out3[i, 0] = s0
        out3[i, 1] = s1
        out3[i, 2] = s2


@njit(cache=True, fastmath=False, nogil=True)
def scatter_residual(r, idx, edofs, fe, Ma, fg, f):  # pragma: no cover - compiled
    """``r[idx] += M a + f - f_g`` with ``f`` (a work array, zeroed here) the element forces ``fe``
    summed at their coordinates ``edofs`` (group numbering), in entry order as ``np.bincount``."""
    for k in range(f.size):
        f[k] = 0.0
    for e in range(edofs.size):
        f[edofs[e]] += fe[e]
    for k in range(idx.size):
        r[idx[k]] += (Ma[k] + f[k]) - fg[k]
