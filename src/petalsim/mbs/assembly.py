"""The compiled equations of a :class:`~petalsim.mbs.System`: residuals, sparse iteration
matrix with a pattern computed once, diagnostics. Implements
:class:`petalsim.solvers.problem.Problem`.

Coordinates: the bodies' coordinates in the order the bodies were added (rigid: ``r, p``; shell:
its element-set vector). Equations: ``M(q) q'' + Phi_q^T lambda - Q(q, q', t) = 0`` with
``Q`` = gravity + force elements - quadratic-velocity terms - shell internal and damping forces.

Assembly: the iteration matrix ``[A11, s Phi_q^T; s Phi_q, D]`` (``A11 = c_m M + c_c C_t +
c_k K_t``) is scattered with one ``np.bincount`` over index maps computed when the model is
compiled (rigid 7x7 blocks, the shells' mass and tangent patterns, force-element blocks,
constraint Jacobians and Hessians, and the multiplier diagonal ``D`` used by switched-off
constraints). A force element with ``has_jacobian = False`` (a dead load: ``Q`` independent of
``q`` and ``q'``) adds no block.

Residuals (the cost of every Newton iteration): all shells in one stacked call of the element
kernel (:class:`~petalsim.mbs.shell_group.ShellGroup`; elastic and Kelvin-Voigt damping forces in
the same pass), the rigid bodies as arrays, and the
constraints' values and Jacobians into one buffer (attachments and rigid-rigid revolute joints
with their servo angles vectorized and compiled; other constraints one by one), scattered with
one ``np.bincount``. Tangents, constraint Hessians and force-element Jacobians are evaluated
only when the iteration matrix is rebuilt.
"""
from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ..errors import InputError
from ..solvers.problem import Problem
from .bodies import RigidGroup
from .constraints import AngleConstraint, Attachment, Normalization, _attachment_kernel
from .forces import TorsionalSpringDamper
from .joints import Revolute, RevoluteBatch
from .pattern import SparsePattern
from .rotation import rotate_hessian_tensor
from .shell_group import ShellBlock, ShellGroup
from ..threads import run_balanced


class Assembly(Problem):
    """Compiled model (see module docstring)."""

    def __init__(self, system):
        self.system = system
        self.g = system.gravity
        self.n = system._n
        rigid = [b for b in system._bodies if b.kind == "rigid"]
        self.group = RigidGroup(rigid) if rigid else None
        self.shells = [ShellBlock(b, self.g) for b in system._bodies if b.kind == "shell"]
        self.modal = [b for b in system._bodies if b.kind == "modal"]
        self._modal_gravity = self.g is not None and bool(np.any(self.g))
        self.forces = list(system._forces)
        cons = ([Normalization(self.group)] if self.group is not None else []) + list(system._constraints)
        for f in self.forces:
            if isinstance(f, TorsionalSpringDamper):
                cons += [c for c in (f.lock, f.hold) if c is not None]
        row = 0
        for c in cons:
            c.row0 = row
            c.rows = slice(row, row + c.m)
            c.gcols = c.gdofs[c.jac_cols]
            c.grows = row + c.jac_rows
            row += c.m
        self.constraints = cons
        self.m = row
        self.joints = [c for c in system._constraints if isinstance(c, Revolute)]
        self.angle_cons = [c for c in cons if isinstance(c, AngleConstraint)]
        self.latches = [f for f in self.forces if isinstance(f, TorsionalSpringDamper) and f.lock is not None]
        self.releases = [f for f in self.forces if isinstance(f, TorsionalSpringDamper) and f.hold is not None]
        for obj in self.constraints + self.forces:
            obj.prepare()
        self.q0, self.v0 = system._initial_state()
        self._scales()
        for sh in self.shells:
            sh.set_length(self.L)
        #: round-off level of the force residual [N] (the integrator's multiplier noise floor)
        self.force_noise = max([sh.force_noise for sh in self.shells], default=0.0)
        self._build_pattern()
        self._build_batches()
        self._shell_group = self._make_shell_group()

    # ------------------------------------------------------------------ scales
    def _newton_scale(self) -> np.ndarray:
        """Newton's increment scales: :attr:`coordinate_scale`, but an ANCF shell's nodal slopes
        at ``L / l`` (``l`` the chart size of the largest element at the node): a slope increment
        ``ds`` moves the element's points by at most ``~0.15 l ds`` (cubic Hermite), so the
        slopes are then held to the accuracy the positions have, and no tighter. At unit scale
        a free corner's slopes, which carry the shells' unresolved high-frequency response, kept
        Newton iterating long after every position had converged."""
        scale = self.coordinate_scale.copy()
        for sh in self.shells:
            body = sh.body
            mesh = getattr(body.element, "mesh", None)
            n_nodes = body.position_dofs.shape[0]
            per_node = body.n // max(1, n_nodes)
            if (mesh is None or per_node * n_nodes != body.n or per_node <= 3 or not np.array_equal(
                    body.position_dofs, per_node * np.arange(n_nodes)[:, None] + np.arange(3))):
                continue
            size = np.sqrt(np.abs(mesh.chart_areas()))
            le = np.zeros(n_nodes)
            np.maximum.at(le, mesh.quads.ravel(), np.repeat(size, mesh.quads.shape[1]))
            le = np.where(le > 0, le, self.L)
            slopes = (body.offset + per_node * np.arange(n_nodes)[:, None]
                      + np.arange(3, per_node)).ravel()
            scale[slopes] = np.maximum(1.0, np.repeat(self.L / le, per_node - 3))
        return scale

    def _scales(self):
        n = self.n
        is_len = np.zeros(n, dtype=bool)
        pts = [np.zeros((0, 3))] + [np.asarray(P, float).reshape(-1, 3) for P in self.system._points]
        radii = [0.0]
        if self.group is not None:
            is_len[self.group.ir.ravel()] = True
            pts.append(self.q0[self.group.ir])
            radii += list(np.sqrt(np.trace(self.group.J, axis1=1, axis2=2) / self.group.mass))
        for sh in self.shells:
            idx = sh.body.offset + sh.body.position_dofs
            is_len[idx.ravel()] = True
            pts.append(self.q0[idx])
        X = np.vstack(pts)
        ext = float(np.linalg.norm(X - X.mean(axis=0), axis=1).max()) if len(X) else 0.0
        self.L = max(1e-3, ext, max(radii))
        self.is_length = is_len
        self.coordinate_scale = np.where(is_len, self.L, 1.0)
        self.newton_scale = self._newton_scale()
        lr = np.concatenate([c.length_rows for c in self.constraints]) if self.constraints else np.zeros(0, bool)
        self.length_rows = lr.astype(bool)
        self.constraint_scale = np.where(self.length_rows, self.L, 1.0)
        diag = []
        if self.group is not None:
            mb = self.group.mass_blocks(self.q0)
            diag.append(np.diagonal(mb, axis1=1, axis2=2).ravel())
        for sh in self.shells:
            diag.append(sh.M.diagonal())
        d = np.concatenate(diag) if diag else np.ones(1)
        d = d[d > 0]
        self.mass_scale = float(np.median(d)) if d.size else 1.0

    # ------------------------------------------------------------------ pattern
    def _build_pattern(self):
        n, N = self.n, self.n + self.m
        blocks = []
        self._bid = {}
        if self.group is not None:
            idx = self.group.idx
            blocks.append((np.repeat(idx, 7, axis=1), np.tile(idx, (1, 7))))
            self._bid["rigid"] = len(blocks) - 1
        for i, sh in enumerate(self.shells):
            o = sh.body.offset
            blocks.append((sh.M_rows + o, sh.M_cols + o))
            blocks.append((sh.K_rows + o, sh.K_cols + o))
            self._bid[("K", i)] = len(blocks) - 1
        for f in self.forces:
            g = f.gdofs
            if getattr(f, "has_jacobian", True):
                blocks.append((np.repeat(g, len(g)), np.tile(g, len(g))))
        for b in self.modal:
            g = b.gdofs
            blocks.append((np.repeat(g, len(g)), np.tile(g, len(g))))
        for c in self.constraints:
            blocks.append((c.gdofs[c.hess_rows], c.gdofs[c.hess_cols]))
            blocks.append((n + c.grows, c.gcols))
            blocks.append((c.gcols, n + c.grows))
        blocks.append((n + np.arange(self.m), n + np.arange(self.m)))
        self.pattern = SparsePattern(N, blocks)

    def _K_values(self, i, K):
        sh = self.shells[i]
        if K.indptr.shape == sh.K_indptr.shape and np.array_equal(K.indptr, sh.K_indptr) \
                and np.array_equal(K.indices, sh.K_indices):
            return K.data
        coo = K.tocoo()
        o = sh.body.offset
        pos = self.pattern.locate(coo.row + o, coo.col + o)
        if pos is None:           # new entries: rebuild the pattern with this tangent's pattern
            sh.K_rows, sh.K_cols = coo.row.astype(np.int64), coo.col.astype(np.int64)
            sh.K_indptr, sh.K_indices = K.indptr.copy(), K.indices.copy()
            self._build_pattern()
            return K.data
        self.pattern.set_map(self._bid[("K", i)], pos)
        sh.K_indptr, sh.K_indices = K.indptr.copy(), K.indices.copy()
        return coo.data

    # ------------------------------------------------------------------ Problem interface
    def residual(self, t, q, v, a, lam):
        n = self.n
        r = np.zeros(n)
        if self.group is not None:
            self.group.add_residual(q, v, a, self.g, r)
        if self._shell_group is not None:
            self._shell_group.add_residual(q, v, a, r)
        else:
            for sh in self.shells:
                sl = sh.sl
                r[sl] += sh.M @ a[sl] + sh.force(q[sl], v[sl]) - sh.fg
        for b in self.modal:
            g = b.gdofs
            r[g] += b.residual(q[g], v[g], a[g])
            if self._modal_gravity:
                r[g] -= b.gravity_force(q[g], self.g)
        for f in self.forces:
            g = f.gdofs
            Q, _, _ = f.evaluate(q[g], v[g], t, False)
            r[g] -= Q
        phi, jd = self._constraints_first(t, q)
        if jd.size:
            r += np.bincount(self._jcols, weights=jd * lam[self._jrows], minlength=n)
        return r, phi

    def _make_shell_group(self):
        """The stacked shell evaluation (:class:`~petalsim.mbs.shell_group.ShellGroup`) if it applies and reproduces the
        per-shell forces at a perturbed state, else ``None``."""
        if len(self.shells) < 2:
            return None
        try:
            grp = ShellGroup(self.shells, self.n)
        except (AttributeError, ValueError, TypeError, ImportError):
            return None
        rng = np.random.default_rng(1)
        q = self.q0 + 1e-6 * self.coordinate_scale * rng.standard_normal(self.n)
        v = 1e-2 * self.coordinate_scale * rng.standard_normal(self.n)
        ref = np.concatenate([sh.force(q[sh.sl], v[sh.sl]) for sh in self.shells])
        got = grp.forces(q, v)
        if not np.allclose(got, ref, rtol=1e-10, atol=1e-10 * max(np.abs(ref).max(), 1e-300)):
            return None
        return grp

    # ------------------------------------------------------------------ constraints, first order
    def _build_batches(self):
        """Index maps of the first-order constraint evaluation (values and Jacobians of all
        constraints in one buffer, in constraint order), and the vectorized groups: all
        attachments, all framed rigid-rigid revolute joints and the angle constraints on them
        (servos, latches); the other constraints are evaluated one by one."""
        cons = self.constraints
        sizes = [c.jac_rows.size for c in cons]
        starts = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        for c, s0, s1 in zip(cons, starts[:-1], starts[1:]):
            c._jsl = slice(int(s0), int(s1))
        self._jrows = np.concatenate([c.grows for c in cons]).astype(np.int64) if cons else np.zeros(0, np.int64)
        self._jcols = np.concatenate([c.gcols for c in cons]).astype(np.int64) if cons else np.zeros(0, np.int64)
        self._jd = np.zeros(self._jrows.size)
        # attachments
        att = [c for c in cons if isinstance(c, Attachment)]
        self._att = None
        if att:
            node_g = np.concatenate([c.gdofs[:c._nr] for c in att])                 # (9 K,)
            body = np.concatenate([np.repeat(c.gdofs[None, c._nr:], c.k, axis=0) for c in att])  # (K, 7)
            V = np.concatenate([c.V for c in att])                                    # (K, 3, 3)
            rows = np.concatenate([c.row0 + np.arange(c.m) for c in att])
            # data positions of the d/dp block of every attachment (the rest is constant)
            dp_pos = np.concatenate([c._jsl.start + c._nr + 3 * c.k + np.arange(36 * c.k) for c in att])
            for c in att:
                self._jd[c._jsl] = c.evaluate(self.q0[c.gdofs], 0.0)[1]
            # d(A(p) u)/dp = T_u p, T_u constant (3, 4, 4) per body vector u: (K, 36, 4)
            T = np.array([[rotate_hessian_tensor(u) for u in Vk] for Vk in V]).reshape(-1, 36, 4)
            self._att = (node_g, body, T, rows, dp_pos)
        # framed rigid-rigid revolutes and the angle constraints on them
        revs = [c for c in cons if RevoluteBatch.supports(c)]
        self._rev = RevoluteBatch(revs) if revs else None
        self._rev_pos = None
        if revs:
            self._rev_rows = np.concatenate([c.row0 + np.arange(5) for c in revs])
            self._rev_pos = np.concatenate([np.arange(c._jsl.start, c._jsl.stop) for c in revs])
            jid = {id(j): i for i, j in enumerate(revs)}
            ang = [c for c in cons if isinstance(c, AngleConstraint) and id(c.joint) in jid]
            self._ang = ang
            self._ang_joint = np.array([jid[id(c.joint)] for c in ang], dtype=np.int64)
            self._ang_rows = np.array([c.row0 for c in ang], dtype=np.int64)
            self._ang_pos = (np.array([c._jsl.start for c in ang], dtype=np.int64)[:, None]
                             + np.arange(14)) if ang else np.zeros((0, 14), np.int64)
        else:
            ang = []
            self._ang = []
        batched = {id(c) for c in att + revs + ang}
        self._generic = [c for c in cons if id(c) not in batched]
        self._deact = [c for c in cons if c.can_deactivate]
        self._first_cache = (None, None, None, None, None)
        self._target_cache = (None, None)
        in_batch = set() if self._rev is None else {id(j) for j in self._rev.joints}
        self._unbatched_joints = [j for j in self.joints if id(j) not in in_batch]

    def _angle_targets(self, t):
        ct, vals = self._target_cache
        if ct != t:
            vals = np.array([c.target(t) for c in self._ang])
            self._target_cache = (t, vals)
        return vals

    def _constraints_first(self, t, q):
        """``(phi (m,), jacobian data)`` of all constraints at ``(t, q)``; switched-off rows and
        their Jacobian entries are zero. Cached for the last ``(t, q)`` (the Newton loop asks for
        the constraints alone, then for the full residual at the same point)."""
        ct, ck, cq, phi, jd = self._first_cache
        key = self._active_key()
        if ct == t and ck == key and cq is not None and np.array_equal(cq, q):
            return phi, jd
        phi = np.zeros(self.m)
        jd = self._jd
        for c in self._generic:
            if not c.active:
                phi[c.rows] = 0.0
                jd[c._jsl] = 0.0
                continue
            val, jdc, _ = c.evaluate(q[c.gdofs], t)
            phi[c.rows] = val
            jd[c._jsl] = jdc
        if self._att is not None:
            node_g, body, T, rows, dp_pos = self._att
            _attachment_kernel()(q, node_g, body, T, rows, dp_pos, phi, jd)
        if self._rev is not None:
            val, jac, _, _ = self._rev.evaluate(q)
            phi[self._rev_rows] = val.ravel()
            jd[self._rev_pos] = jac.ravel()
            if self._ang:
                th, g = self._rev.angles(q)
                act = np.array([c.active for c in self._ang])
                val = np.where(act, th[self._ang_joint] - self._angle_targets(t), 0.0)
                phi[self._ang_rows] = val
                jd[self._ang_pos] = g[self._ang_joint] * act[:, None]
        self._first_cache = (t, key, q.copy(), phi, jd)
        return phi, jd

    def iteration_matrix(self, t, q, v, a, lam, c_m, c_c, c_k, s):
        vals = []
        if self.group is not None:
            vals.append(self.group.iteration_blocks(q, v, a, c_m, c_c, c_k).ravel())
        tangents = self._shell_tangents(q) if (c_k != 0.0 or c_c != 0.0) else None
        for i, sh in enumerate(self.shells):
            vals.append(c_m * sh.M_data)
            if tangents is None:
                vals.append(np.zeros(sh.K_rows.size))
                continue
            vals.append((c_k + c_c * sh.beta) * self._K_values(i, tangents[i]))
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
        for b in self.modal:
            g = b.gdofs
            B = c_m * b.mass_matrix(q[g])
            if not first_only:
                Kt, Ct = b.tangents(q[g], v[g], a[g], self.g)
                B = B + c_k * Kt + c_c * Ct
            vals.append(B.ravel())
        diag = np.zeros(self.m)
        for c in self.constraints:
            nh, nj = c.hess_rows.size, c.jac_rows.size
            if not c.active:
                vals += [np.zeros(nh), np.zeros(nj), np.zeros(nj)]
                diag[c.rows] = 1.0
                continue
            _, jd, hd = c.evaluate(q[c.gdofs], t, None if first_only else lam[c.rows])
            vals.append(c_k * hd if hd is not None and hd.size else np.zeros(nh))
            vals += [s * jd, s * jd]
        vals.append(diag)
        return self.pattern.assemble(vals)

    def _shell_tangents(self, q):
        """Every shell's elastic tangent, the shells spread over the threads by their size
        (the shells are disjoint, and the kernel releases the GIL)."""
        out = [None] * len(self.shells)

        def one(i):
            sh = self.shells[i]
            out[i] = sh.tangent(q[sh.sl])
        run_balanced(one, [sh.body.n for sh in self.shells])
        return out

    def constraint_residual(self, t, q):
        """``Phi(q, t) (m,)`` only (zero on switched-off rows)."""
        return self._constraints_first(t, q)[0].copy()

    def constraint_phi_t(self, t):
        out = np.zeros(self.m)
        for c in self.constraints:
            if c.active:
                out[c.rows] = c.phi_t(t)
        return out

    def constraint_rates(self, t, q, v):
        out = np.zeros(self.m)
        for c in self.constraints:
            if not c.active:
                continue
            _, jd, _ = c.evaluate(q[c.gdofs], t)
            out[c.rows] = np.bincount(c.jac_rows, weights=jd * v[c.gcols], minlength=c.m) + c.phi_t(t)
        return out

    def constraint_gamma(self, t, q, v):
        out = np.zeros(self.m)
        for c in self.constraints:
            if c.active:
                out[c.rows] = -c.quad_terms(q[c.gdofs], v[c.gdofs], t) - c.phi_tt(t)
        return out

    def _active_key(self):
        return tuple(c.active for c in self._deact)

    def inactive_rows(self):
        key = self._active_key()
        cached = getattr(self, "_inactive_cache", None)
        if cached is not None and cached[0] == key:
            return cached[1].copy()
        mask = np.zeros(self.m, dtype=bool)
        for c in self.constraints:
            if not c.active:
                mask[c.rows] = True
        self._inactive_cache = (key, mask)
        return mask.copy()

    def constraint_violation(self, phi) -> float:
        """Largest constraint residual as a length [m]: dimensionless rows times ``L``."""
        if self.m == 0:
            return 0.0
        w = np.where(self.length_rows, 1.0, self.L)
        e = np.abs(phi) * w
        e[self.inactive_rows()] = 0.0
        return float(e.max())

    def breakpoints(self) -> np.ndarray:
        """Sorted times [s] where a drive or a spring's release is not smooth (servo laws'
        starts, ends and knots; releases and the ends of their ramps)."""
        times = [b for c in self.angle_cons for b in getattr(c, "breakpoints", ())]
        times += [b for f in self.forces for b in getattr(f, "breakpoints", ())]
        return np.unique(np.asarray(times, dtype=float))

    def event_fraction(self, q):
        """Smallest fraction of the last step at which a latch target was crossed, or None."""
        fr = [f.crossing_fraction(q[f.gdofs]) for f in self.latches]
        fr = [x for x in fr if x is not None]
        return min(fr) if fr else None

    def after_step(self, t, q, v, a, lam) -> bool:
        batched = self._rev
        if batched is not None:
            batched.accept(q)
        for j in self._unbatched_joints:
            j.accept(q[j.gdofs])
        restart = False
        for f in self.releases:
            if f.check_release(t):
                restart = True
        for f in self.latches:
            if f.check_latch(q[f.gdofs]):
                restart = True
        self._first_cache = (None, None, None, None, None)
        return restart

    # ------------------------------------------------------------------ co-rotated factors
    def corotation_reference(self, q):
        """The shells' node positions, stacked ``(n_nodes, 3)``, at ``q`` (where the Newton
        matrix was factorized), for :meth:`corotations`; ``None`` without shells."""
        if not self.shells:
            return None
        return q[self._corotation_index[0]]

    @cached_property
    def _corotation_index(self):
        """The shells' node position coordinates stacked ``(n_nodes, 3)``, and where each shell's
        rows start (``(n_shells + 1,)``)."""
        rows = np.concatenate([sh.pos_idx for sh in self.shells]).astype(np.int64)
        start = np.concatenate([[0], np.cumsum([len(sh.pos_idx) for sh in self.shells])])
        return rows, start.astype(np.int64)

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
        slopes) and the rotation of its nodes from ``ref`` to ``q`` (least-squares rigid fit,
        Kabsch)."""
        from ._corotation_numba import rigid_rotations_kernel
        rows, start = self._corotation_index
        R = np.empty((len(self.shells), 3, 3))
        rigid_rotations_kernel(ref, q[rows], start, R)
        return [(sh.sl, R[i]) for i, sh in enumerate(self.shells)]

    # ------------------------------------------------------------------ diagnostics
    def energies(self, q, v, t=None):
        """Kinetic and potential energy ``(T, V)`` [J] (strain, gravity, springs)."""
        return self._mechanics(q, v, t)[:2]

    def momenta(self, q, v):
        """Linear and angular momentum about the origin ``(P, L)``."""
        return self._mechanics(q, v, t=None, energy=False)[2:4]

    def linear_momentum(self, q, v):
        """Total linear momentum [kg m/s] (the first of :meth:`momenta`, without the angular:
        every co-rotated Newton increment asks for it)."""
        P = self.group.momenta(q, v)[0] if self.group is not None else np.zeros(3)
        if self.shells:
            idx, _, _, W, _ = self._shell_stack
            P = P + W @ v[idx]
        for b in self.modal:
            P = P + b.momenta(q[b.gdofs], v[b.gdofs])[0]
        return P

    def center_of_mass(self, q):
        return self._mechanics(q, np.zeros(self.n), t=None, energy=False)[4]

    def _mechanics(self, q, v, t, energy=True, shell_strain_energy=None):
        """``(T, V, P, L, center of mass)`` in one pass: the ANCF shells' ``M v`` once (stacked),
        their strain energies on the thread pool (the shells are disjoint; the kernel releases the
        GIL) unless given (``shell_strain_energy`` [J], from :meth:`shell_strain_energies`).
        ``energy=False``: ``T = V = 0`` (the momenta and the centre of mass alone)."""
        T, V = 0.0, 0.0
        if energy and shell_strain_energy is not None:
            V = float(shell_strain_energy)
        elif energy and self._shell_group is not None:
            V = float(self._shell_group.strain_energies(q).sum())
        elif energy:
            U = np.zeros(len(self.shells))

            def strain(i):
                sh = self.shells[i]
                U[i] = sh.body.element.strain_energy(q[sh.sl])
            run_balanced(strain, [sh.body.n for sh in self.shells])
            V = float(U.sum())
        P, L, mt, mx = np.zeros(3), np.zeros(3), 0.0, np.zeros(3)
        if self.group is not None:
            rig = self.group.mechanics(q, v, self.g)
            if energy:
                T += rig[0]
                V += rig[1]
            P, L = rig[2:5].copy(), rig[5:8].copy()
            mt += self.group.mass.sum()
            mx += rig[8:11]
        if self.shells:            # all ANCF shells at once (their M, gravity and mass rows stacked)
            idx, M, fg, W, m_s = self._shell_stack
            qs, vs = q[idx], v[idx]
            Mv = M @ vs if self._shell_group is None else self._shell_group.mass_times(vs)
            if energy:
                T += 0.5 * float(vs @ Mv)
                V -= float(qs @ fg)
            P = P + W @ vs
            L = L + _sum_of_cross(qs, Mv)
            mt, mx = mt + m_s, mx + W @ qs
        for b in self.modal:
            x, xd = q[b.gdofs], v[b.gdofs]
            m_b, mx_b = b.mass_moment(x)
            if energy:
                T += b.kinetic_energy(x, xd)
                V += b.strain_energy(x) - float(self.g @ mx_b)
            Pb, Lb = b.momenta(x, xd)
            P, L, mt, mx = P + Pb, L + Lb, mt + m_b, mx + mx_b
        if energy:
            for f in self.forces:
                V += f.potential(q[f.gdofs], t)
        return T, V, P, L, (mx / mt if mt > 0 else mx)

    @cached_property
    def _shell_stack(self):
        """The ANCF shells' coordinates ``idx``, block-diagonal mass matrix, gravity forces, mass
        rows (:attr:`ShellBody.mass_rows`) and total mass (the stacked shell group's own
        ``idx``, ``M`` and ``fg`` where it exists: the same shells in the same order)."""
        grp = self._shell_group
        if grp is not None:
            idx, M, fg = grp.idx, grp.M, grp.fg
        else:
            idx = np.concatenate([np.arange(sh.sl.start, sh.sl.stop) for sh in self.shells])
            M = sp.block_diag([sh.M for sh in self.shells], format="csr")
            fg = np.concatenate([sh.fg for sh in self.shells])
        W = np.hstack([sh.body.mass_rows for sh in self.shells])
        mass = sum(sh.body.mass_moment(np.zeros(sh.body.n))[0] for sh in self.shells)
        return idx, M, fg, W, mass

    @property
    def has_shell_group(self) -> bool:
        """True when the ANCF shells are evaluated stacked (:meth:`shell_strain_energies` then
        computes their strain energies for several states at once)."""
        return self._shell_group is not None

    def shell_strain_energies(self, Q) -> np.ndarray | None:
        """The ANCF shells' total strain energy [J] of each state ``Q (n_states, n)``, computed
        together (:meth:`ShellGroup.strain_energies_of_states`), for :meth:`output`'s
        ``shell_strain_energy``; ``None`` without a stacked shell group (then each output
        computes its own)."""
        if self._shell_group is None:
            return None
        return self._shell_group.strain_energies_of_states(Q).sum(axis=1)

    def output(self, t, q, v, a, lam, shell_strain_energy=None):
        """The state's mechanics (energies, momenta, centre of mass), joint angles, rates,
        accelerations, torques and forces, and constraint violation; ``shell_strain_energy``:
        the ANCF shells' strain energy at this state if already computed (a batch of outputs)."""
        T, V, P, L, com = self._mechanics(q, v, t, shell_strain_energy=shell_strain_energy)
        nj = len(self.joints)
        ang, rate, acc, tau = np.zeros(nj), np.zeros(nj), np.zeros(nj), np.zeros(nj)
        force = np.zeros((nj, 3))
        batched = _batch_angle_rates(self._rev, q, v, a) if self._rev is not None else {}
        for i, j in enumerate(self.joints):
            g = j.gdofs
            if id(j) in batched:
                ang[i], rate[i], acc[i] = batched[id(j)]
            elif j.mode == "framed":
                ang[i], rate[i], acc[i] = _framed_angle_rates(j, q[g], v[g], a[g])
            else:
                th = j.angle(q[g], True)
                gr = th.jac[0]
                ang[i] = th.val[0]
                rate[i] = gr @ v[g]
                acc[i] = gr @ a[g] + v[g] @ th.hess_or_zero()[0] @ v[g]
            force[i] = lam[j.row0:j.row0 + 3]
        jid = {id(j): i for i, j in enumerate(self.joints)}
        for f in self.forces:
            if f.joint is not None:
                tau[jid[id(f.joint)]] += f.torque(q[f.gdofs], v[f.gdofs], t)
        for c in self.angle_cons:
            if c.active:
                tau[jid[id(c.joint)]] -= lam[c.row0]
        _, phi = self._phi(q, t)
        return dict(kinetic_energy=T, potential_energy=V, energy=T + V, momentum_linear=P,
                    momentum_angular=L, center_of_mass=com, joint_angle=ang,
                    joint_rate=rate, joint_accel=acc, joint_torque=tau, joint_force=force,
                    constraint_violation=self.constraint_violation(phi))

    def _phi(self, q, t):
        return None, self._constraints_first(t, q)[0].copy()

    # ------------------------------------------------------------------ redundancy
    def check_redundancy(self, max_entries: int = 4_000_000):
        """Raise :class:`InputError` if the active constraint equations are linearly dependent.

        Dense rank-revealing QR of ``Phi_q^T`` at the initial configuration; skipped (returns
        False) when ``m * n > max_entries`` (then a singular factorization reports it).
        """
        act = ~self.inactive_rows()
        m = int(act.sum())
        if m == 0 or m * self.n > max_entries:
            return m == 0
        Jd = np.zeros((self.m, self.n))
        for c in self.constraints:
            if c.active:
                _, jd, _ = c.evaluate(self.q0[c.gdofs], 0.0)
                np.add.at(Jd, (c.grows, c.gcols), jd)
        Jd = Jd[act]
        Jd = Jd / np.maximum(np.abs(Jd).max(axis=1, keepdims=True), 1e-300)
        _, R, piv = sla.qr(Jd.T, mode="economic", pivoting=True)
        d = np.abs(np.diag(R))
        rank = int(np.sum(d > max(m, self.n) * np.finfo(float).eps * 1e3 * d[0]))
        if m > self.n or rank < m:
            owners = []
            rows = np.flatnonzero(act)
            for r in rows[piv[rank:]]:
                for c in self.constraints:
                    if c.row0 <= r < c.row0 + c.m and c.name not in owners:
                        owners.append(c.name)
            raise InputError(f"constraints: {m - rank} of the {m} constraint equations are redundant "
                             f"(linearly dependent), involving {owners}; remove the repeated ones "
                             "(e.g. do not fix a body that a joint already fixes, or close a loop "
                             "of revolute joints with a spherical joint)")
        return True


def _sum_of_cross(x, y):
    """``sum_i x_i x y_i`` of two ``(3 k,)`` vectors of ``k`` stacked 3-vectors, as six strided
    dot products (``cross(...).sum(0)`` built a ``(k, 3)`` temporary: 0.1 ms per output on the
    telescope)."""
    x0, x1, x2 = x[0::3], x[1::3], x[2::3]
    y0, y1, y2 = y[0::3], y[1::3], y[2::3]
    return np.array([x1 @ y2 - x2 @ y1, x2 @ y0 - x0 @ y2, x0 @ y1 - x1 @ y0])


def _batch_angle_rates(batch, q, v, a):
    """:func:`_framed_angle_rates` of every joint of a :class:`RevoluteBatch` in three compiled
    calls: ``{id(joint): (angle, rate, acceleration)}``."""
    th, grad = batch.angles(q)
    vl, al = v[batch.idx], a[batch.idx]
    speed = float(np.max(np.abs(vl))) if vl.size else 0.0
    curv = np.zeros(len(th))
    if speed > 0.0:
        eps = 1e-5 / speed
        gp = batch.evaluate(q + eps * v)[3]
        gm = batch.evaluate(q - eps * v)[3]
        curv = np.einsum("ji,ji->j", gp - gm, vl) / (2.0 * eps)
    batch.prepare()
    rate = np.einsum("ji,ji->j", grad, vl)
    acc = np.einsum("ji,ji->j", grad, al) + curv
    return {id(j): (float(th[k]), float(rate[k]), float(acc[k])) for k, j in enumerate(batch.joints)}


def _framed_angle_rates(joint, x, v, a):
    """Angle, rate and acceleration of a framed revolute joint from its closed-form first-order
    angle: ``theta'' = grad . a + v^T H v``, the curvature term by a central difference of the
    gradient along ``v`` (the angle is smooth; a step of 1e-5 in the coordinates leaves ~1e-9 of it, far
    below what an output shows), three closed-form gradients instead of the Jet Hessians."""
    th = joint.angle(x, False)
    grad = th.jac[0]
    speed = float(np.max(np.abs(v)))
    curv = 0.0
    if speed > 0.0:
        eps = 1e-5 / speed
        _, gp = joint._framed_first(x + eps * v, True)
        _, gm = joint._framed_first(x - eps * v, True)
        curv = float((gp - gm) @ v) / (2.0 * eps)
    return float(th.val[0]), float(grad @ v), float(grad @ a) + curv

