"""Statics and modes of a single shell: boundary conditions, loads, path following.

Workflow::

    model = ps.ShellModel(mesh, laminate)                  # curvature="exact" by default
    model.clamp(nodes); model.pin(nodes); model.symmetry(nodes, normal=(1, 0, 0))
    model.add_force(nodes, (0, 0, 1.0))                   # [N] per node, times the load factor
    res = model.solve_static(steps=20)                    # or method="arc-length" / "displacement"
    freqs_hz, modes = model.modes(6)

Boundary conditions fix components of nodal vectors (position, r_u, r_v) at their reference
values. They are applied by elimination: ``q = q_ref + T z`` with ``T`` a sparse matrix whose
columns are orthonormal and span the free directions, so any plane of symmetry (not only a
coordinate plane) is exact.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .elements.kirchhoff import KirchhoffShell
from .errors import InputError
from .mesh import ShellMesh
from .statics import StaticResult, solve_path


class ShellModel:
    """A shell of ANCF thin-shell elements with boundary conditions and loads.

    Parameters
    ----------
    mesh, laminate, curvature, quadrature, membrane, stabilization
        See :class:`~petalsim.elements.kirchhoff.KirchhoffShell`.
    """

    def __init__(self, mesh: ShellMesh, laminate, curvature: str = "exact", quadrature="full",
                 membrane: str = "assumed", stabilization: float | None = None):
        self.mesh = mesh
        extra = {} if stabilization is None else {"stabilization": stabilization}
        self.element = KirchhoffShell(mesh, laminate, curvature=curvature, quadrature=quadrature,
                                      membrane=membrane, **extra)
        self.n_dof = self.element.n_dof
        # fixed directions per nodal vector (3 * n_nodes vectors), as lists of unit 3-vectors
        self._fixed: dict[int, list[np.ndarray]] = {}
        self._load = np.zeros(self.n_dof)

    # ------------------------------------------------------------------ boundary conditions
    @classmethod
    def from_element(cls, element) -> "ShellModel":
        """A model on an existing element set (its mesh, laminate and options)."""
        self = cls.__new__(cls)
        self.mesh = element.mesh
        self.element = element
        self.n_dof = element.n_dof
        self._fixed = {}
        self._load = np.zeros(self.n_dof)
        return self

    def _nodes(self, nodes, name: str) -> np.ndarray:
        idx = np.atleast_1d(np.asarray(nodes, dtype=np.int64))
        if idx.size == 0:
            raise InputError(f"{name}: the node set is empty")
        if idx.min() < 0 or idx.max() >= self.mesh.n_nodes:
            raise InputError(f"{name}: node indices must lie in 0..{self.mesh.n_nodes - 1}")
        return idx

    def _fix(self, vector: int, direction) -> None:
        self._fixed.setdefault(int(vector), []).append(np.asarray(direction, dtype=float))
        self.__dict__.pop("_reduction", None)

    def clamp(self, nodes) -> None:
        """Fix position and both gradients of ``nodes`` (a clamped edge)."""
        for i in self._nodes(nodes, "clamp"):
            for k in range(3):
                for e in np.eye(3):
                    self._fix(3 * i + k, e)

    def pin(self, nodes) -> None:
        """Fix the positions of ``nodes`` only (simply supported / hinged)."""
        for i in self._nodes(nodes, "pin"):
            for e in np.eye(3):
                self._fix(3 * i, e)

    def fix_components(self, nodes, components, vector: str = "r") -> None:
        """Fix global components (0=x, 1=y, 2=z) of one nodal vector (``"r"``, ``"r_u"``, ``"r_v"``)."""
        k = {"r": 0, "r_u": 1, "r_v": 2}.get(vector)
        if k is None:
            raise InputError(f"vector: must be 'r', 'r_u' or 'r_v', got {vector!r}")
        for i in self._nodes(nodes, "fix_components"):
            for c in np.atleast_1d(components):
                if c not in (0, 1, 2):
                    raise InputError(f"components: must be 0, 1 or 2, got {c!r}")
                self._fix(3 * i + k, np.eye(3)[c])

    def symmetry(self, nodes, normal) -> None:
        """Impose a plane of symmetry with unit ``normal`` through ``nodes``.

        The position moves in the plane; a chart gradient tangent to the plane stays in it and a
        gradient crossing the plane stays along its normal (the chart must be symmetric about
        the plane, which the mesh generators' charts are).
        """
        m = np.asarray(normal, dtype=float)
        if m.shape != (3,) or np.linalg.norm(m) == 0:
            raise InputError(f"symmetry normal: must be a non-zero 3-vector, got {normal!r}")
        m = m / np.linalg.norm(m)
        for i in self._nodes(nodes, "symmetry"):
            self._fix(3 * i, m)
            for k in (1, 2):
                G = self.mesh.gradients[i, k - 1]
                g = np.linalg.norm(G)
                if abs(G @ m) < 1e-9 * g:
                    self._fix(3 * i + k, m)
                elif np.linalg.norm(np.cross(G, m)) < 1e-9 * g:
                    for e in np.linalg.svd(m[None, :])[2][1:]:
                        self._fix(3 * i + k, e)
                else:
                    raise InputError(f"symmetry: the chart gradient {('r_u', 'r_v')[k - 1]} at node {i} "
                                     "is neither in nor normal to the symmetry plane")

    @property
    def _reduction(self) -> sp.csr_matrix:
        """``T (n_dof, n_free)``: q = q_ref + T z."""
        if "_reduction" in self.__dict__:
            return self.__dict__["_reduction"]
        n_vec = 3 * self.mesh.n_nodes
        rows, cols, vals = [], [], []
        col = 0
        for v in range(n_vec):
            dirs = self._fixed.get(v)
            if not dirs:
                basis = np.eye(3)
            else:
                D = np.array(dirs)
                _, s, vt = np.linalg.svd(D)
                rank = int(np.sum(s > 1e-10))
                basis = vt[rank:]
            for b in basis:
                nz = np.flatnonzero(np.abs(b) > 1e-15)
                rows += list(3 * v + nz)
                cols += [col] * nz.size
                vals += list(b[nz])
                col += 1
        T = sp.csr_matrix((vals, (rows, cols)), shape=(self.n_dof, col))
        self.__dict__["_reduction"] = T
        return T

    # ------------------------------------------------------------------ loads
    def add_force(self, nodes, force) -> None:
        """Dead point force ``force (3,)`` [N] on each of ``nodes``, scaled by the load factor."""
        F = np.asarray(force, dtype=float)
        if F.shape != (3,) or not np.all(np.isfinite(F)):
            raise InputError(f"force: must be a finite 3-vector [N], got {force!r}")
        for i in self._nodes(nodes, "add_force"):
            self._load[9 * i:9 * i + 3] += F

    def add_edge_load(self, nodes, line_force) -> None:
        """Dead line load ``line_force (3,)`` [N/m] on the element edges inside ``nodes``."""
        self._load += self.element.edge_load(self._nodes(nodes, "add_edge_load"), line_force)

    def add_surface_load(self, traction) -> None:
        """Dead distributed load ``traction (3,)`` [N/m^2] over the whole (reference) surface."""
        self._load += self.element.surface_load(traction)

    def add_load_vector(self, load) -> None:
        """A consistent load vector ``(n_dof,)`` [N, N m] on the nodal coordinates (e.g. the
        inertial load ``-M a`` of a prescribed acceleration field), scaled by the load factor."""
        f = np.asarray(load, dtype=float)
        if f.shape != (self.n_dof,) or not np.all(np.isfinite(f)):
            raise InputError(f"load: must be a finite vector of length {self.n_dof}, got shape {f.shape}")
        self._load += f

    @property
    def load_vector(self) -> np.ndarray:
        """Reference load vector (load factor 1), shape (n_dof,)."""
        return self._load.copy()

    # ------------------------------------------------------------------ analyses
    def solve_static(self, steps: int = 10, *, method: str = "load", max_load: float = 1.0,
                     control=None, tol: float = 1e-10, max_iter: int = 30,
                     arc_length: float | None = None) -> StaticResult:
        """Nonlinear static equilibrium ``f_int(q) = lambda F`` along a load path.

        Parameters
        ----------
        steps
            Number of load (or arc-length / displacement) increments.
        method
            ``"load"``: equal load-factor increments up to ``max_load``; ``"arc-length"``:
            Crisfield's cylindrical arc length (passes limit points); ``"displacement"``: the
            component ``control = (node, component, target [m])`` is driven to ``target`` in equal
            increments and the load factor follows.
        tol
            Convergence on the increment: position changes below ``tol`` times the mesh size
            and gradient changes below ``tol`` (dimensionless).

        Returns
        -------
        StaticResult with one entry per converged step (the reference state not included).
        If a step does not converge the result holds the converged steps and
        ``status="failed"`` with the reason in ``message``.
        """
        if not isinstance(steps, (int, np.integer)) or steps < 1:
            raise InputError(f"steps: must be an integer >= 1, got {steps!r}")
        if method not in ("load", "arc-length", "displacement"):
            raise InputError(f"method: must be 'load', 'arc-length' or 'displacement', got {method!r}")
        T = self._reduction
        F = T.T @ self._load
        if not np.any(F) and method != "displacement":
            raise InputError("solve_static: no load applied (add_force / add_edge_load first)")
        el = self.element
        q0 = el.q_ref

        def residual_tangent(z, lam):
            f, K = el.internal_force_and_tangent(q0 + T @ z)
            return T.T @ f - lam * F, (T.T @ K @ T).tocsc()

        ctrl = None
        if method == "displacement":
            if control is None:
                raise InputError("control: needed for method='displacement' as (node, component, target)")
            node, comp, target = control
            e = np.zeros(self.n_dof)
            e[9 * int(node) + int(comp)] = 1.0
            ctrl = (T.T @ e, float(target))
        scale = self._increment_scale(T)
        return solve_path(residual_tangent, F, T.shape[1], steps=steps, method=method,
                          max_load=max_load, control=ctrl, tol=tol, max_iter=max_iter,
                          scale=scale, arc_length=arc_length,
                          expand=lambda z: q0 + T @ z)

    def solve_linear(self, load_factor: float = 1.0) -> np.ndarray:
        """Linear static solution about the reference: full coordinates ``q (n_dof,)``."""
        T = self._reduction
        f0, K = self.element.internal_force_and_tangent(self.element.q_ref)
        rhs = T.T @ (load_factor * self._load - f0)
        z = spla.spsolve((T.T @ K @ T).tocsc(), rhs)
        return self.element.q_ref + T @ z

    def _increment_scale(self, T) -> np.ndarray:
        """Per reduced coordinate: 1 / characteristic size (mesh size for positions, 1 for slopes)."""
        span = np.ptp(self.mesh.nodes, axis=0).max()
        w = np.ones(self.n_dof)
        w.reshape(-1, 3, 3)[:, 0, :] = 1.0 / span
        return np.abs(T.T) @ w

    def modes(self, n: int = 6, q=None):
        """Lowest ``n`` natural frequencies [Hz] and mode shapes about ``q`` (default: reference).

        Returns ``(freqs_hz (n,), modes (n, n_dof))``; modes are mass-normalized full coordinate
        vectors (zero on fixed directions). Free structures give near-zero rigid-body modes.
        """
        T = self._reduction
        if not isinstance(n, (int, np.integer)) or not 1 <= n < T.shape[1]:
            raise InputError(f"n: must be an integer in 1..{T.shape[1] - 1}, got {n!r}")
        q = self.element.q_ref if q is None else q
        _, K = self.element.internal_force_and_tangent(q)
        Kr = (T.T @ K @ T).tocsc()
        Mr = (T.T @ self.element.mass_matrix @ T).tocsc()
        shift = -1e-6 * abs(Kr.diagonal()).max() / abs(Mr.diagonal()).max()
        w2, phi = spla.eigsh(Kr, k=n, M=Mr, sigma=shift, which="LM")
        order = np.argsort(w2)
        w2, phi = w2[order], phi[:, order]
        freqs = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
        return freqs, (T @ phi).T

    def displacement(self, q, nodes) -> np.ndarray:
        """Nodal displacements ``(n, 3)`` [m] of the state ``q`` from the reference."""
        el = self.element
        return el.positions(q, nodes) - el.positions(el.q_ref, nodes)

    def ply_stresses(self, q, xi=(0.0, 0.0)):
        """Fibre-frame stresses ``(n_el, n_ply, 2, 3)`` [Pa] at the bottom and top of every ply at
        the parent point ``xi`` of every element (needs a single laminate for all elements)."""
        eps, kap = self.element.strains_at(q, xi)
        return self.element.laminates[0].ply_stresses(eps, kap)

    def failure_indices(self, q, xi=(0.0, 0.0)):
        """Tsai-Wu failure index ``(n_el, n_ply, 2)`` at the parent point ``xi`` of every element."""
        eps, kap = self.element.strains_at(q, xi)
        return self.element.laminates[0].failure_indices(eps, kap)
