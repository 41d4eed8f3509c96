"""4-node ANCF thin (Kirchhoff-Love) shell for laminated shells with a curved reference.

Nodal coordinates (9 per node, global frame): the position ``r`` and its chart gradients
``r_u, r_v``. Global dof ``9*i + 3*k + c`` is component ``c`` of vector ``k`` (0: r, 1: r_u,
2: r_v) of node ``i``; equivalently the coordinates are ``3 n_nodes`` coefficient vectors
``q.reshape(-1, 3)``, vector ``3*i + k``. Interpolation: the incomplete-cubic functions of
:class:`petalsim.elements.acm.AffineBasis`, defined in each element's affine chart coordinates,
so that every cubic field of the chart is reproduced (patch test on trapezoids and kites).

Strains, in the orthonormal frame ``(e1, e2)`` of the *reference* tangent plane at each
quadrature point (``e1`` = the laminate's 0-degree direction there, projected on the tangent
plane):

* membrane (Green-Lagrange) ``eps = 1/2 c^T (a_bar - A) c``, with ``a_ab = r_a . r_b`` over the
  chart coordinates and ``a_bar - A = P (a - A)`` the assumed-strain field of
  :mod:`petalsim.elements.membrane` (a linear field per element plus a small stabilizing share of
  the compatible strain: the remedy for membrane locking) or, with ``membrane="compatible"``, the
  pointwise strain itself;
* bending (change of curvature) ``kappa = -c^T (b - B) c`` with ``b_ab = r_ab . n``,

where ``n = r_u x r_v / |r_u x r_v|``, capitals are the same quantities of the reference and
``c = d(u, v)/d(s1, s2)`` maps the local orthonormal coordinates to chart ones (``c^T A c = I``).
The tangential part of ``r_ab`` drops out of ``r_ab . n`` exactly, so no Christoffel terms are
needed. Subtracting ``B`` makes a curved reference stress-free; ``curvature="ignored"`` drops it
(a curved mesh whose stress-free shape is flat: a prestressed shell, kept for studies; the
paper's flat-plate comparison is a flat mesh). Stress resultants ``[N, M] = ABD [eps, kappa]``
(Voigt, engineering shear, laminate frame), strain energy ``U = 1/2 int [eps, kappa].[N, M] dA``
over the reference area, n x n Gauss points per element (default 4 x 4).

Structural damping is Kelvin-Voigt: resultants ``beta ABD [eps_dot, kappa_dot]`` from the exact
strain rates (zero for any rigid motion, so linear and angular momentum are conserved), added to
the elastic ones in the same pass: ``f_d = beta K_mat(q) q'`` with the material tangent.

Forces ``f = dU/dq`` and the exact tangent ``K = d^2U/dq^2`` (material + geometric) are evaluated
for all elements and points at once; the mass matrix ``M = int rho_h S^T S dA`` is constant.

Kernels: ``"numba"`` (default, :mod:`._kirchhoff_numba`: one compiled pass over elements that
adds the tangent straight into the CSR data) and ``"reference"`` (the vectorized NumPy
formulation in this module, the specification; tested to agree to round-off).
``PETALSIM_KERNEL`` selects one.

This module holds the element class and the dispatch between the two kernels; the NumPy
formulation is :mod:`petalsim.elements.shell_numpy`. The reference kinematics are :mod:`petalsim.elements.shell_reference`, the tangent's
sparsity :mod:`petalsim.elements.shell_sparsity`, mass and loads
:mod:`petalsim.elements.shell_loads`, strain recovery :mod:`petalsim.elements.shell_recovery`.
"""
from __future__ import annotations

import os
from functools import cached_property, lru_cache

import numpy as np
import scipy.sparse as sp

from ..errors import InputError
from ..mesh import ShellMesh
from ..threads import map_chunks, run_balanced
from . import acm, shell_loads, shell_numpy, shell_recovery
from .membrane import DEFAULT_STABILIZATION, assumed_strain_operator
from .quadrature import square_rule
from .shell_loads import SurfaceRule
from .shell_reference import reference_geometry
from .shell_sparsity import CsrPattern, csr_pattern, tangent_parts

__all__ = ["KirchhoffShell", "SurfaceRule", "default_backend", "tangent_parts"]

_BACKENDS = ("numba", "reference")
#: largest condition number of an element's nodal functionals (a distortion check)
_MAX_CONDITIONING = 1e10


#: smallest chunk of elements per thread for the forces: handing a chunk to a sleeping thread
#: costs about as much as a chunk of this many elements (benchmarks/README.md)
FORCE_CHUNK = 128
_NO_DATA = np.zeros(0)


@lru_cache(maxsize=1)
def _numba_kernel():
    """The compiled kernel, imported on first use (so that building a model without forces does
    not import Numba)."""
    from ._kirchhoff_numba import shell_kernel
    return shell_kernel


def default_backend() -> str:
    """Kernel of new :class:`KirchhoffShell` objects: ``"numba"``, or what the environment
    variable ``PETALSIM_KERNEL`` (``numba`` or ``reference``) says."""
    env = os.environ.get("PETALSIM_KERNEL", "").strip().lower()
    if env and env not in _BACKENDS:
        raise InputError(f"PETALSIM_KERNEL: must be one of {_BACKENDS}, got {env!r}")
    return env or "numba"


class KirchhoffShell:
    """ANCF thin-shell elements on a :class:`~petalsim.mesh.ShellMesh` with one laminate.

    Parameters
    ----------
    mesh
        Reference mid-surface; its nodal positions and gradients are the reference coordinates.
    laminate
        A :class:`~petalsim.laminate.Laminate` (needs ``abd (6, 6)`` [N/m, N, N m] and
        ``areal_density`` [kg/m^2]), or a sequence of them, one per element.
    curvature
        ``"exact"`` (default): change of curvature from the curved reference (stress-free);
        ``"ignored"``: reference curvature taken as zero (a prestressed shell, see module doc).
    quadrature
        ``n`` for n x n Gauss points per element, 2..8 (``"full"`` = 4, the default).
    membrane
        ``"assumed"`` (default): assumed membrane strains (:mod:`petalsim.elements.membrane`);
        ``"compatible"``: the pointwise membrane strain of the interpolation (locks on coarse
        curved meshes; kept for comparison).
    stabilization
        Share ``gamma`` of the compatible membrane strain kept by ``"assumed"``, in (0, 1].
    """

    def __init__(self, mesh: ShellMesh, laminate, curvature: str = "exact", quadrature="full",
                 membrane: str = "assumed", stabilization: float = DEFAULT_STABILIZATION):
        if curvature not in ("exact", "ignored"):
            raise InputError(f"curvature: must be 'exact' or 'ignored', got {curvature!r}")
        if membrane not in ("assumed", "compatible"):
            raise InputError(f"membrane: must be 'assumed' or 'compatible', got {membrane!r}")
        n = 4 if quadrature == "full" else quadrature
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 2 <= n <= 8:
            raise InputError(f"quadrature: must be 'full' or an int 2..8 (n x n Gauss points), "
                             f"got {quadrature!r}")
        gamma = float(stabilization)
        if not 0.0 < gamma <= 1.0:
            raise InputError(f"stabilization: must be in (0, 1], got {stabilization!r}")
        self.mesh = mesh
        self.curvature = curvature
        self.quadrature = int(n)
        self.membrane = membrane
        self.stabilization = gamma
        self._backend = default_backend()
        n_el = mesh.n_elements
        lams = list(laminate) if isinstance(laminate, (list, tuple)) else [laminate] * n_el
        if len(lams) != n_el:
            raise InputError(f"laminate: expected one laminate or {n_el} (one per element), got {len(lams)}")
        self.laminates = lams
        self._abd = np.ascontiguousarray([np.asarray(l.abd, dtype=float) for l in lams])  # (n_el, 6, 6)
        self._rho_h = np.array([float(l.areal_density) for l in lams])                    # (n_el,)
        self.n_nodes = mesh.n_nodes
        self.n_dof = 9 * mesh.n_nodes
        # coefficient vectors of each element: (n_el, 12) = 3 * node + kind
        self.ecoef = np.ascontiguousarray((3 * mesh.quads[:, :, None] + np.arange(3)).reshape(n_el, 12))
        self.edofs = (3 * self.ecoef[:, :, None] + np.arange(3)).reshape(n_el, 36)
        self.q_ref = np.concatenate([mesh.nodes[:, None, :], mesh.gradients], axis=1).ravel()
        self.basis = acm.AffineBasis(mesh.chart[mesh.quads])
        if np.any(np.abs(np.linalg.det(self.basis.J0)) < 1e-14) or \
                np.any(~np.isfinite(self.basis.conditioning)) or \
                np.any(self.basis.conditioning > _MAX_CONDITIONING):
            bad = int(np.argmax(np.nan_to_num(self.basis.conditioning, nan=np.inf)))
            raise InputError(f"mesh: element {bad} is degenerate or too distorted for the "
                             "incomplete-cubic interpolation (check its corner order and shape)")
        self._build_rule()

    # ------------------------------------------------------------------ precomputation
    def _build_rule(self) -> None:
        """Shape rows, reference metric and curvature, local frames, weights and the assumed
        membrane-strain operator at the n x n Gauss points."""
        xi, w = square_rule(self.quadrature)
        x, detJ = self.basis.chart_points(xi)
        if np.any(detJ <= 0):
            raise InputError("mesh: an element is inverted or not convex in its chart "
                             "(quads must be counter-clockwise)")
        S = self.basis.rows_at(self.basis.local(x), acm.ROWS[1:])            # (n_el, nq, 5, 12)
        self.S = np.ascontiguousarray(S)
        # each element's rows transposed, (n_el, 12, 5 n_qp): the compiled force path's layout
        self.ST = np.ascontiguousarray(self.S.reshape(S.shape[0], -1, S.shape[-1]).transpose(0, 2, 1))
        ref = reference_geometry(S, self.q_ref.reshape(-1, 3)[self.ecoef],
                                 lambda R1: self.reference_direction(x, R1), self.curvature)
        self.wdA = np.ascontiguousarray(w[None, :] * detJ * ref.L)             # [m^2]
        self.Tm = np.ascontiguousarray(ref.Tm)
        self.A = np.ascontiguousarray(ref.A)
        self.B = np.ascontiguousarray(ref.B)
        self.frames = ref.frames                                               # (n_el, nq, 3, 3)
        if self.membrane == "assumed":
            self.P = assumed_strain_operator(self.basis.local(x), self.wdA, self.stabilization)
        else:
            self.P = np.ascontiguousarray(np.broadcast_to(np.eye(xi.shape[0]), (x.shape[0],) + (xi.shape[0],) * 2))

    def reference_direction(self, x: np.ndarray, R1: np.ndarray) -> np.ndarray:
        """0-degree direction at the points ``x (n_el, nq, 2)``: the mesh's direction field,
        its per-element directions, or the chart's u direction ``R_u``."""
        mesh = self.mesh
        if mesh.direction_field is not None:
            d = np.asarray(mesh.direction_field(x.reshape(-1, 2)), dtype=float)
            if d.shape != (x.shape[0] * x.shape[1], 3) or not np.all(np.isfinite(d)):
                raise InputError("mesh.direction_field: must return finite (n, 3) directions")
            return d.reshape(R1.shape)
        if mesh.directions is not None:
            return np.broadcast_to(mesh.directions[:, None, :], R1.shape).copy()
        return R1.copy()

    # ------------------------------------------------------------------ energy, forces, tangent
    def kinematics(self, q: np.ndarray) -> np.ndarray:
        """``g (n_el, n_qp, 5, 3)``: r_u, r_v, r_uu, r_vv, r_uv at the points."""
        c = np.asarray(q, dtype=float).reshape(-1, 3)[self.ecoef]
        return np.einsum("eqdk,ekc->eqdc", self.S, c)

    def strain_energy(self, q: np.ndarray, backend: str | None = None) -> float:
        """Strain energy ``U(q)`` [J]."""
        if (self._backend if backend is None else backend) == "numba":
            from ._kirchhoff_numba import strain_energy_kernel
            qc = np.ascontiguousarray(np.asarray(q, dtype=float).reshape(-1, 3))
            return float(strain_energy_kernel(qc, self.ecoef, self.S, self.wdA, self.Tm, self.A,
                                              self.B, self.P, self._abd))
        eps, kap, _, _ = shell_numpy.strains(self, self.kinematics(q))
        e = np.concatenate([eps, kap], -1)
        s = np.einsum("eij,eqj->eqi", self._abd, e)
        return float(0.5 * np.sum(self.wdA * np.sum(e * s, -1)))

    def internal_force(self, q: np.ndarray, v: np.ndarray | None = None, beta: float = 0.0) -> np.ndarray:
        """Generalized internal force ``f = dU/dq`` [N or N m], shape (n_dof,); with a velocity
        ``v`` and ``beta`` [s] > 0 plus the Kelvin-Voigt damping force ``beta K_mat(q) v``."""
        return self._evaluate(q, False, v, beta)[0]

    def internal_force_and_tangent(self, q: np.ndarray):
        """``(f (n_dof,), K (n_dof, n_dof) csr)`` with ``K = d f / d q`` (exact, symmetric)."""
        return self._evaluate(q, True)

    def damping_force(self, q: np.ndarray, v: np.ndarray, beta: float) -> np.ndarray:
        """Kelvin-Voigt structural damping ``f_d = beta int B(q)^T ABD (eps_dot, kappa_dot) dA``,
        i.e. ``beta K_mat(q) v`` with the *material* tangent only, shape (n_dof,).

        The resultants come from the exact strain rates, which vanish for any rigid motion, so
        the damping dissipates only deformation and conserves linear and angular momentum
        (``beta K(q) v`` with the full tangent does not: its geometric part turns a rigid rotation
        of a stressed shell into a spurious torque). ``beta`` [s].
        """
        return self._evaluate(q, False, v, beta, elastic=False)[0]

    def _evaluate(self, q, tangent: bool, v=None, beta: float = 0.0, elastic: bool = True,
                  backend: str | None = None):
        """Forces (elastic and/or damping) and, if ``tangent``, the assembled elastic tangent."""
        backend = self._backend if backend is None else backend
        if backend not in _BACKENDS:
            raise InputError(f"backend: must be one of {_BACKENDS}, got {backend!r}")
        q = np.asarray(q, dtype=float)
        damped = v is not None and beta > 0.0
        if backend == "reference":
            fe, Ke = self._element_reference(q, tangent, v if damped else None, beta, elastic)
            f = np.bincount(self.edofs.ravel(), weights=fe.ravel(), minlength=self.n_dof)
            return f, (self._pattern.assemble(Ke.reshape(len(Ke), -1)) if tangent else None)
        n_el = self.mesh.n_elements
        fe = np.zeros((n_el, 36))
        qc = np.ascontiguousarray(q.reshape(-1, 3))
        vc = np.ascontiguousarray(np.asarray(v, dtype=float).reshape(-1, 3)) if damped else qc
        betas = np.full(n_el, float(beta) if damped else 0.0)
        kernel, w_el = _numba_kernel(), 1.0 if elastic else 0.0

        def run(a, b, data, scatter):          # elements a..b-1 (the kernel releases the GIL)
            kernel(qc, vc, betas[a:b], w_el, self.ecoef[a:b], self.S[a:b], self.ST[a:b], self.wdA[a:b],
                   self.Tm[a:b], self.A[a:b], self.B[a:b], self.P[a:b], self._abd[a:b], tangent,
                   fe[a:b], data, scatter)
        if not tangent:
            # element forces are independent rows: chunks on the threads, bits as in one call
            no_scatter = np.zeros((1, 1), dtype=self._pattern.indices.dtype)
            map_chunks(lambda a, b: run(a, b, _NO_DATA, no_scatter), n_el, min_chunk=FORCE_CHUNK)
            return np.bincount(self.edofs.ravel(), weights=fe.ravel(), minlength=self.n_dof), None
        # the tangent's element matrices add into shared entries: each part of the elements into
        # its own copy, summed in part order. The parts depend on the mesh alone, not on the thread
        # count, so the tangent has the same bits on any number of threads.
        bounds = tangent_parts(n_el)
        datas = np.zeros((len(bounds) - 1, self._pattern.nnz))
        scatter = self._pattern.scatter
        run_balanced(lambda i: run(bounds[i], bounds[i + 1], datas[i], scatter[bounds[i]:bounds[i + 1]]),
                     np.diff(bounds))
        data = datas[0]
        for extra in datas[1:]:
            data += extra
        return np.bincount(self.edofs.ravel(), weights=fe.ravel(), minlength=self.n_dof), self._pattern.matrix(data)

    def _element_reference(self, q, tangent, v, beta, elastic):
        """Element forces ``(n_el, 36)`` (edofs order) and tangents ``(n_el, 36, 36)`` of the
        NumPy formulation (:func:`petalsim.elements.shell_numpy.element_forces`)."""
        return shell_numpy.element_forces(self, q, tangent, v, beta, elastic)

    # ------------------------------------------------------------------ sparsity, mass, loads, recovery
    @cached_property
    def _pattern(self) -> CsrPattern:
        """CSR pattern of the tangent and the element scatter map (:mod:`.shell_sparsity`)."""
        return csr_pattern(self.mesh.quads, self.n_nodes)

    def surface_rule(self, n: int = 4) -> SurfaceRule:
        """n x n Gauss points of every element on the reference surface (see :class:`SurfaceRule`)."""
        return shell_loads.surface_rule(self, n)

    @cached_property
    def scalar_mass_matrix(self) -> sp.csr_matrix:
        """Mass matrix on the coefficient vectors, ``(3 n_nodes, 3 n_nodes)`` [kg, kg m, kg m^2]."""
        return shell_loads.scalar_mass_matrix(self, self._rho_h)

    @cached_property
    def mass_matrix(self) -> sp.csr_matrix:
        """Constant mass matrix ``(n_dof, n_dof)``: ``scalar_mass_matrix kron I3``."""
        return sp.kron(self.scalar_mass_matrix, sp.identity(3), format="csr")

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        Mh = self.scalar_mass_matrix
        pos = np.arange(0, 3 * self.n_nodes, 3)
        return float(Mh[pos].sum())

    def node_position_dofs(self, nodes) -> np.ndarray:
        """Global dofs of the positions of ``nodes``: shape (n, 3)."""
        return 9 * np.asarray(nodes, dtype=np.int64)[:, None] + np.arange(3)

    def positions(self, q: np.ndarray, nodes=None) -> np.ndarray:
        """Nodal positions ``(n, 3)`` [m] from the coordinates ``q``."""
        r = np.asarray(q).reshape(-1, 3, 3)[:, 0, :]
        return r if nodes is None else r[np.asarray(nodes)]

    def edge_load(self, nodes, line_force) -> np.ndarray:
        """Consistent generalized force of a dead line load ``line_force (3,)`` [N/m] on the element
        edges whose two end nodes are both in ``nodes`` (reference arc length)."""
        return shell_loads.edge_load(self, nodes, line_force)

    def surface_load(self, traction) -> np.ndarray:
        """Consistent generalized force of a dead load ``traction (3,)`` [N/m^2] per reference area."""
        return shell_loads.surface_load(self, traction)

    def strains_at(self, q: np.ndarray, xi=(0.0, 0.0)):
        """Membrane strains ``eps (n_el, 3)`` and curvatures ``kappa (n_el, 3)`` (local Voigt,
        laminate frame) of every element at the parent point ``xi``
        (:func:`petalsim.elements.shell_recovery.strains_at`)."""
        return shell_recovery.strains_at(self, q, xi)
