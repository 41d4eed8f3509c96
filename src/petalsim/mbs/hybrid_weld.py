"""The weld of a rigid body to a marker of a hybrid-coordinate body
(:class:`~petalsim.mbs.hybrid.HybridBody`): six equations, closed-form derivatives."""
from __future__ import annotations

import numpy as np

from ._hybrid_numba import weld_first
from .constraints import DenseConstraint
from .hybrid import _skew
from .jet import Jet
from .rotation import rotate_hessian_tensor, rotation_matrix


class HybridWeld(DenseConstraint):
    """A rigid body welded to the marker of a modal body's node set (:meth:`HybridBody.marker_maps`):
    the body's point at the marker and its axes follow the marker, whose position and small
    rotation are linear in the modal coordinates and carried by the frame:

        x_b + A_b s_b - [x_f + A_f (c + P eta)] = 0,
        e_i(A_b) . (A_f (d_j + D_j eta)) = 0  for (i, j) = (1, 2), (2, 3), (3, 1),

    ``d_j`` the body's initial axes in the frame, ``D_j = -[d_j x] Theta`` (the marker's small
    rotation acting on them). A point of a rigid body rotated by Euler parameters is quadratic in
    them (``A(p) s = p . T(s) p / 2``) and these terms are linear in ``eta``, so the equations'
    first and second derivatives are closed-form (cf. RBE3/MarkerSuperElementRigid markers of
    commercial and open FFRF codes)."""

    kind = "hybrid_weld"

    def __init__(self, name, modal, body, nodes):
        super().__init__(name)
        self.m = 6
        fr = modal.frame
        c, P, Theta = modal.marker_maps(nodes)
        nm = modal.n
        self.gdofs = np.r_[body.dofs(), fr.dofs(), modal.offset + np.arange(nm)].astype(np.int64)
        self.length_rows = np.array([True] * 3 + [False] * 3)
        self._set_dense_pattern()
        Ab0, Af0 = rotation_matrix(body.p0), rotation_matrix(fr.p0)
        s_b = Ab0.T @ (fr.r0 + Af0 @ c - body.r0)          # the marker in the body
        d = (Af0.T @ Ab0).T                                 # rows: the body's axes in the frame
        # the four carried vectors: the marker point, then the body's three axes in the frame
        self.C = np.vstack([c, d])                                         # (4, 3)
        self.L = np.stack([P] + [-_skew(dj) @ Theta for dj in d])          # (4, 3, n_m)
        self.Te = np.stack([rotate_hessian_tensor(e) for e in np.eye(3)])  # (3, 3, 4, 4)
        self.Tb = np.stack([rotate_hessian_tensor(v) for v in (s_b, *np.eye(3))])   # (4, 3, 4, 4)
        self.n_loc = len(self.gdofs)
        self._C_c, self._L_c = (np.ascontiguousarray(a, dtype=float) for a in (self.C, self.L))
        self._Te_c, self._Tb_c = (np.ascontiguousarray(a, dtype=float) for a in (self.Te, self.Tb))

    def jet(self, x, t, second):
        """The six equations' values, Jacobian and (``second``) Hessians over the local
        coordinates (body 0:7, frame 7:14, eta 14:), all four carried vectors of each side at once."""
        n = self.n_loc
        if not second:                       # the residuals' path, compiled
            val, jac = np.empty(6), np.empty((6, n))
            weld_first(np.ascontiguousarray(x, dtype=float), self._C_c, self._L_c, self._Te_c,
                       self._Tb_c, val, jac)
            return Jet(val, jac, None, False)
        pb, pf, eta = x[3:7], x[10:14], x[14:]
        Jb = self.Tb @ pb                                       # (4, 3, 4): d(A_b s)/dp
        vb = 0.5 * (Jb @ pb)
        vb[0] += x[:3]
        U = self.C + self.L @ eta                               # (4, 3)
        Tu = np.einsum("vk,kabc->vabc", U, self.Te)             # (4, 3, 4, 4)
        Jf = Tu @ pf
        vf = 0.5 * (Jf @ pf)
        vf[0] += x[7:10]
        jb = np.zeros((4, 3, n))
        jb[:, :, 3:7] = Jb
        jb[0, :, :3] = np.eye(3)
        jf = np.zeros((4, 3, n))
        jf[:, :, 10:14] = Jf
        jf[:, :, 14:] = np.einsum("ij,vjm->vim", rotation_matrix(pf), self.L)
        jf[0, :, 7:10] = np.eye(3)
        pairs = ((1, 2), (2, 3), (3, 1))
        val = np.concatenate([vb[0] - vf[0], [vb[i] @ vf[j] for i, j in pairs]])
        jac = np.vstack([jb[0] - jf[0]] + [vb[i] @ jf[j] + vf[j] @ jb[i] for i, j in pairs])
        hess = None
        if second:
            hb = np.zeros((4, 3, n, n))
            hb[:, :, 3:7, 3:7] = self.Tb
            hf = np.zeros((4, 3, n, n))
            hf[:, :, 10:14, 10:14] = Tu
            cross = np.einsum("vkm,kabc,c->vabm", self.L, self.Te, pf)     # (4, 3, 4, n_m)
            hf[:, :, 10:14, 14:] = cross
            hf[:, :, 14:, 10:14] = np.swapaxes(cross, 2, 3)
            hess = np.empty((6, n, n))
            hess[:3] = hb[0] - hf[0]
            for r, (i, j) in enumerate(pairs):
                t_ = jb[i].T @ jf[j]
                hess[3 + r] = t_ + t_.T + np.einsum("a,anm->nm", vb[i], hf[j]) + np.einsum("a,anm->nm", vf[j], hb[i])
        return Jet(val, jac, hess, second)
