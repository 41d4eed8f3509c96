"""Shell meshes of 4-node quadrilaterals on a parametrized surface, with node sets (one class and its generators).

A :class:`ShellMesh` describes the *reference* (stress-free) mid-surface of a shell by a
material chart: each node has chart coordinates ``chart[i] = (u, v)``, its position
``nodes[i] = R(u, v)`` and the chart gradients ``gradients[i] = (dR/du, dR/dv)``.  The ANCF
thin-shell element uses exactly these as its nodal coordinates (position and in-plane
gradients, 9 per node), so a curved reference enters the element through the gradients and
needs no approximation of the surface other than the element's own interpolation.

Workflow::

    mesh = ps.mesh.rectangle(10.0, 1.0, nx=16, ny=1)
    tip = mesh.nodes_where(lambda p: np.isclose(p[:, 0], 10.0))
    rotated = mesh.transformed(rotation_matrix, translation)

Generators (each validates its inputs and adds named node sets, see their docstrings):
:func:`rectangle`, :func:`annular_sector`, :func:`cylindrical_panel`, :func:`spherical_cap`
(the F-DST octagon and petals are in :mod:`petalsim.fdst.mesh`). The surface maps they use (``*_surface``) are public, exact and analytic; use
:func:`structured` or :func:`from_chart` to mesh other charts.

Array conventions: ``nodes (n_nodes, 3)`` [m], ``chart (n_nodes, 2)`` [chart units, usually m],
``gradients (n_nodes, 2, 3)`` [m per chart unit], ``quads (n_el, 4)`` counter-clockwise in the
chart (so the surface normal is ``dR/du x dR/dv``). The laminate's reference (0-degree)
direction is ``direction_field(uv (n, 2)) -> (n, 3)``, a function of the chart evaluated by the
element at every quadrature point (for a petal: the local meridian), or ``directions (n_el, 3)``,
one per element, or by default the chart's u direction; the element projects it on the tangent
plane.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .errors import InputError, require_finite, require_positive

SurfaceMap = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass(frozen=True, eq=False)
class ShellMesh:
    """Reference mid-surface mesh of 4-node quadrilaterals (see module docstring)."""

    nodes: np.ndarray
    chart: np.ndarray
    gradients: np.ndarray
    quads: np.ndarray
    node_sets: dict = field(default_factory=dict)
    directions: np.ndarray | None = None
    direction_field: Callable[[np.ndarray], np.ndarray] | None = None

    def __post_init__(self):
        nodes = np.asarray(self.nodes, dtype=float)
        chart = np.asarray(self.chart, dtype=float)
        grads = np.asarray(self.gradients, dtype=float)
        quads = np.asarray(self.quads, dtype=np.int64)
        n = nodes.shape[0]
        if nodes.ndim != 2 or nodes.shape[1] != 3:
            raise InputError(f"mesh.nodes: expected shape (n, 3), got {nodes.shape}")
        if chart.shape != (n, 2):
            raise InputError(f"mesh.chart: expected shape ({n}, 2), got {chart.shape}")
        if grads.shape != (n, 2, 3):
            raise InputError(f"mesh.gradients: expected shape ({n}, 2, 3), got {grads.shape}")
        if quads.ndim != 2 or quads.shape[1] != 4:
            raise InputError(f"mesh.quads: expected shape (n_el, 4), got {quads.shape}")
        if quads.size and (quads.min() < 0 or quads.max() >= n):
            raise InputError(f"mesh.quads: node indices must lie in 0..{n - 1}")
        if not (np.all(np.isfinite(nodes)) and np.all(np.isfinite(grads))):
            raise InputError("mesh.nodes/gradients: must be finite (got NaN or inf)")
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "chart", chart)
        object.__setattr__(self, "gradients", grads)
        object.__setattr__(self, "quads", quads)
        sets = {k: np.asarray(v, dtype=np.int64) for k, v in dict(self.node_sets).items()}
        object.__setattr__(self, "node_sets", sets)
        if self.directions is not None:
            d = np.broadcast_to(np.asarray(self.directions, dtype=float), (quads.shape[0], 3)).copy()
            object.__setattr__(self, "directions", d)
        if self.direction_field is not None and not callable(self.direction_field):
            raise InputError("mesh.direction_field: expected a function of chart points (n, 2) -> (n, 3)")

    @property
    def n_nodes(self) -> int:
        return self.nodes.shape[0]

    @property
    def n_elements(self) -> int:
        return self.quads.shape[0]

    def nodes_where(self, predicate: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """Indices of the nodes whose reference positions ``p (n_nodes, 3)`` satisfy ``predicate``."""
        mask = np.asarray(predicate(self.nodes), dtype=bool)
        if mask.shape != (self.n_nodes,):
            raise InputError(f"nodes_where: predicate must return a bool array of shape ({self.n_nodes},)")
        return np.flatnonzero(mask)

    def chart_nodes_where(self, predicate: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """Indices of the nodes whose chart coordinates ``uv (n_nodes, 2)`` satisfy ``predicate``."""
        mask = np.asarray(predicate(self.chart), dtype=bool)
        return np.flatnonzero(mask)

    def transformed(self, rotation=None, translation=(0.0, 0.0, 0.0)) -> "ShellMesh":
        """The same mesh moved rigidly: ``x -> rotation @ x + translation`` (chart unchanged)."""
        Q = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
        t = np.asarray(translation, dtype=float)
        dirs = None if self.directions is None else self.directions @ Q.T
        field_ = None
        if self.direction_field is not None:
            def field_(uv, f=self.direction_field, Q=Q):
                return np.asarray(f(uv)) @ Q.T
        return ShellMesh(self.nodes @ Q.T + t, self.chart, self.gradients @ Q.T, self.quads,
                         self.node_sets, dirs, field_)

    def with_directions(self, directions) -> "ShellMesh":
        """The same mesh with a laminate reference direction: a function of the chart points
        ``(n, 2) -> (n, 3)`` (evaluated at every quadrature point), one direction per element
        ``(n_el, 3)`` or one for all ``(3,)``."""
        if callable(directions):
            return ShellMesh(self.nodes, self.chart, self.gradients, self.quads, self.node_sets,
                             None, directions)
        return ShellMesh(self.nodes, self.chart, self.gradients, self.quads, self.node_sets, directions)

    def normals(self) -> np.ndarray:
        """Unit reference normals at the nodes, ``(n_nodes, 3)``."""
        a = np.cross(self.gradients[:, 0], self.gradients[:, 1])
        return a / np.linalg.norm(a, axis=1, keepdims=True)

    def chart_areas(self) -> np.ndarray:
        """Signed chart area of each quad ``(n_el,)`` (shoelace); positive = counter-clockwise."""
        c = self.chart[self.quads]                      # (n_el, 4, 2)
        x, y = c[..., 0], c[..., 1]
        return 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)

    def element_areas(self) -> np.ndarray:
        """Approximate reference surface area of each quad ``(n_el,)`` [m^2].

        2x2 Gauss rule on the parent square of ``|dR/du x dR/dv|`` (interpolated bilinearly from
        the nodes) times the determinant of the bilinear chart Jacobian. Exact for flat meshes
        whose area density is bilinear in the chart; second-order accurate otherwise.
        """
        c = self.chart[self.quads]                                            # (n_el, 4, 2)
        dens = np.linalg.norm(np.cross(self.gradients[:, 0], self.gradients[:, 1]), axis=1)
        d = dens[self.quads]                                                  # (n_el, 4)
        g = 1.0 / np.sqrt(3.0)
        xi_n = np.array([-1.0, 1.0, 1.0, -1.0])
        eta_n = np.array([-1.0, -1.0, 1.0, 1.0])
        total = np.zeros(self.n_elements)
        for xi in (-g, g):
            for eta in (-g, g):
                N = 0.25 * (1 + xi_n * xi) * (1 + eta_n * eta)
                dN_dxi = 0.25 * xi_n * (1 + eta_n * eta)
                dN_deta = 0.25 * eta_n * (1 + xi_n * xi)
                J0 = np.einsum("a,eak->ek", dN_dxi, c)
                J1 = np.einsum("a,eak->ek", dN_deta, c)
                det = J0[:, 0] * J1[:, 1] - J0[:, 1] * J1[:, 0]
                total += (d @ N) * det
        return total


def structured(u: np.ndarray, v: np.ndarray, surface: SurfaceMap, node_sets=None,
               directions=None) -> ShellMesh:
    """A structured mesh of the chart grid ``u (nu,) x v (nv,)`` mapped by ``surface``.

    ``surface(U, V)`` takes chart coordinates of equal shape ``(...)`` and returns
    ``(R, R_u, R_v)`` of shape ``(..., 3)``. Node ``i + nu * j`` sits at ``(u[i], v[j])``.
    Node sets ``u0, u1, v0, v1`` (the four chart edges) and ``corners`` are added.
    """
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    nu, nv = u.size, v.size
    U, V = np.meshgrid(u, v, indexing="xy")   # shape (nv, nu): node index = i + nu * j
    R, Ru, Rv = surface(U.ravel(), V.ravel())
    chart = np.column_stack([U.ravel(), V.ravel()])
    grads = np.stack([Ru, Rv], axis=1)
    ids = np.arange(nu * nv).reshape(nv, nu)
    quads = np.column_stack([ids[:-1, :-1].ravel(), ids[:-1, 1:].ravel(),
                             ids[1:, 1:].ravel(), ids[1:, :-1].ravel()])
    sets = {"u0": ids[:, 0], "u1": ids[:, -1], "v0": ids[0, :], "v1": ids[-1, :],
            "corners": np.array([ids[0, 0], ids[0, -1], ids[-1, -1], ids[-1, 0]])}
    sets.update(node_sets or {})
    return ShellMesh(R, chart, grads, quads, sets, directions)


def require_count(name: str, n, minimum: int = 1) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < minimum:
        raise InputError(f"{name}: must be an integer >= {minimum}, got {n!r}")
    return int(n)


def rectangle(length_x: float, length_y: float, nx: int, ny: int, origin=(0.0, 0.0)) -> ShellMesh:
    """Flat rectangle ``[0, length_x] x [0, length_y]`` in the x-y plane (corner at ``origin``).

    Chart coordinates are (x, y) [m]; the normal is +z.
    """
    a = require_positive("length_x", length_x)
    b = require_positive("length_y", length_y)
    nx, ny = require_count("nx", nx), require_count("ny", ny)
    x0, y0 = map(float, origin)

    def plane(U, V):
        R = np.column_stack([U, V, np.zeros_like(U)])
        Ru = np.tile([1.0, 0.0, 0.0], (U.size, 1))
        Rv = np.tile([0.0, 1.0, 0.0], (U.size, 1))
        return R, Ru, Rv

    return structured(np.linspace(x0, x0 + a, nx + 1), np.linspace(y0, y0 + b, ny + 1), plane)


def from_chart(chart, quads, surface: SurfaceMap, node_sets=None, directions=None) -> ShellMesh:
    """A mesh of arbitrary quads on given chart points ``chart (n, 2)`` mapped by ``surface``.

    ``quads (n_el, 4)`` must be counter-clockwise in the chart; ``surface`` is as in
    :func:`structured`. Use it for unstructured or non-rectangular charts.
    """
    chart = np.asarray(chart, dtype=float)
    R, Ru, Rv = surface(chart[:, 0], chart[:, 1])
    return ShellMesh(R, chart, np.stack([Ru, Rv], axis=1), quads, node_sets or {}, directions)


def grid_quads(ids: np.ndarray) -> np.ndarray:
    """Quads of a logically structured id grid ``ids (nv, nu)`` (u fastest), as in :func:`structured`."""
    return np.column_stack([ids[:-1, :-1].ravel(), ids[:-1, 1:].ravel(),
                            ids[1:, 1:].ravel(), ids[1:, :-1].ravel()])


def _snapped(mesh: ShellMesh, node_sets: dict, directions=None) -> ShellMesh:
    """``mesh`` with trigonometric round-off (|x| < 1e-14 of the largest entry) set to exact zero."""
    nodes, grads = mesh.nodes.copy(), mesh.gradients.copy()
    nodes[np.abs(nodes) < 1e-14 * np.abs(nodes).max()] = 0.0
    grads[np.abs(grads) < 1e-14 * np.abs(grads).max()] = 0.0
    return ShellMesh(nodes, mesh.chart, grads, mesh.quads, node_sets, directions)


def _angle(name: str, value) -> float:
    """A positive angle of at most one turn [rad]."""
    a = require_finite(name, value)
    if not 0.0 < a <= 2.0 * np.pi:
        raise InputError(f"{name}: must be in (0, 2 pi] rad, got {value!r}")
    return a


# ----------------------------------------------------------------------------------------------
# Surface maps (chart -> R, R_u, R_v), exact and analytic. Each returns a SurfaceMap.
# ----------------------------------------------------------------------------------------------

def polar_plane_surface(r_ref: float) -> SurfaceMap:
    """The x-y plane in the chart ``(u, v) = (r, r_ref * theta)`` (theta in radians from +x).

    Normal ``R_u x R_v = (r / r_ref) e_z`` (+z).
    """
    r_ref = require_positive("r_ref", r_ref)

    def surface(U, V):
        U = np.asarray(U, dtype=float)
        th = np.asarray(V, dtype=float) / r_ref
        c, s, z = np.cos(th), np.sin(th), np.zeros_like(th)
        R = np.stack([U * c, U * s, z], axis=-1)
        Ru = np.stack([c, s, z], axis=-1)
        Rv = np.stack([-U * s / r_ref, U * c / r_ref, z], axis=-1)
        return R, Ru, Rv

    return surface


_AXES = {"x": (0, 1, 2), "y": (1, 2, 0), "z": (2, 0, 1)}


def cylinder_surface(radius: float, axis: str = "x") -> SurfaceMap:
    """Cylinder of ``radius`` about a coordinate axis in the chart ``(u, v) = (a, radius * phi)``.

    With ``(a, b, c)`` the cyclic permutation starting at ``axis`` ((x, y, z), (y, z, x) or
    (z, x, y)): ``R = a e_a + radius (sin(phi) e_b + cos(phi) e_c)``, i.e. phi is measured from
    ``+e_c`` toward ``+e_b`` (for axis "x": from +z toward +y). Normal: outward radial.
    """
    radius = require_positive("radius", radius)
    if axis not in _AXES:
        raise InputError(f"axis: must be one of 'x', 'y', 'z', got {axis!r}")
    ia, ib, ic = _AXES[axis]

    def surface(U, V):
        U = np.asarray(U, dtype=float)
        phi = np.asarray(V, dtype=float) / radius
        s, c = np.sin(phi), np.cos(phi)
        R = np.zeros(U.shape + (3,))
        Ru = np.zeros_like(R)
        Rv = np.zeros_like(R)
        R[..., ia], R[..., ib], R[..., ic] = U, radius * s, radius * c
        Ru[..., ia] = 1.0
        Rv[..., ib], Rv[..., ic] = c, -s
        return R, Ru, Rv

    return surface


def sphere_surface(radius: float) -> SurfaceMap:
    """Sphere about the origin in the chart ``(u, v) = (radius * theta, radius * psi)``.

    theta is the polar angle from +z, psi the azimuth from +x toward +y:
    ``R = radius (sin(theta) cos(psi), sin(theta) sin(psi), cos(theta))``. Normal: outward.
    """
    radius = require_positive("radius", radius)

    def surface(U, V):
        th = np.asarray(U, dtype=float) / radius
        ps = np.asarray(V, dtype=float) / radius
        st, ct, sp, cp = np.sin(th), np.cos(th), np.sin(ps), np.cos(ps)
        R = radius * np.stack([st * cp, st * sp, ct], axis=-1)
        Ru = np.stack([ct * cp, ct * sp, -st], axis=-1)
        Rv = np.stack([-st * sp, st * cp, np.zeros_like(st)], axis=-1)
        return R, Ru, Rv

    return surface


def plane_surface(height: float = 0.0) -> SurfaceMap:
    """The horizontal plane ``z = height`` in the plan-view chart ``(u, v) = (x, y)``; normal +z."""
    z0 = float(height)

    def surface(U, V):
        x = np.asarray(U, dtype=float)
        y = np.asarray(V, dtype=float)
        one, zero = np.ones_like(x), np.zeros_like(x)
        return (np.stack([x, y, np.full_like(x, z0)], axis=-1), np.stack([one, zero, zero], axis=-1),
                np.stack([zero, one, zero], axis=-1))

    return surface


def paraboloid_surface(focal_length: float) -> SurfaceMap:
    """Paraboloid ``z = (x^2 + y^2) / (4 f)`` in the plan-view chart ``(u, v) = (x, y)``.

    ``R_u = (1, 0, x / (2 f))``, ``R_v = (0, 1, y / (2 f))``; normal ``(-x/2f, -y/2f, 1)``:
    upward, on the concave side (toward the focus).
    """
    f = require_positive("focal_length", focal_length)

    def surface(U, V):
        x = np.asarray(U, dtype=float)
        y = np.asarray(V, dtype=float)
        z = (x * x + y * y) / (4.0 * f)
        one, zero = np.ones_like(x), np.zeros_like(x)
        R = np.stack([x, y, z], axis=-1)
        Ru = np.stack([one, zero, x / (2.0 * f)], axis=-1)
        Rv = np.stack([zero, one, y / (2.0 * f)], axis=-1)
        return R, Ru, Rv

    return surface


def paraboloid_area(focal_length: float, radius: float) -> float:
    """Exact area of the paraboloid ``z = r^2/(4f)`` over the disk ``r <= radius``.

    ``A = (8 pi f^2 / 3) ((1 + radius^2 / (4 f^2))^(3/2) - 1)``.
    """
    f = require_positive("focal_length", focal_length)
    a = require_positive("radius", radius, allow_zero=True)
    return 8.0 * np.pi * f * f / 3.0 * np.expm1(1.5 * np.log1p(a * a / (4.0 * f * f)))


# ----------------------------------------------------------------------------------------------
# Generators
# ----------------------------------------------------------------------------------------------

def annular_sector(r_inner: float, r_outer: float, angle: float, nr: int, ntheta: int,
                   start: float = 0.0) -> ShellMesh:
    """Flat annular sector ``r_inner <= r <= r_outer``, ``start <= theta <= start + angle`` (x-y plane).

    Chart ``(u, v) = (r, r_mid * theta)`` [m] with ``r_mid = (r_inner + r_outer) / 2`` and theta
    the polar angle in radians from +x (absolute, not relative to ``start``); normal +z.
    ``angle`` [rad] in (0, 2 pi], ``start`` [rad] any finite value.
    ``nr`` elements radially, ``ntheta`` circumferentially. Node sets (ordered along the edge,
    increasing theta resp. r): ``inner``, ``outer``, ``start`` (theta = start), ``end``
    (theta = start + angle), plus the ``u0/u1/v0/v1/corners`` of :func:`structured`. With
    ``angle = 2 pi`` the ``start`` and ``end`` nodes coincide in position but stay distinct
    (a slit ring).
    """
    ri = require_positive("r_inner", r_inner)
    ro = require_positive("r_outer", r_outer)
    if ro <= ri:
        raise InputError(f"r_outer: must be > r_inner = {ri!r}, got {r_outer!r}")
    ang = _angle("angle", angle)
    st = require_finite("start", start)
    nr, ntheta = require_count("nr", nr), require_count("ntheta", ntheta)
    r_mid = 0.5 * (ri + ro)
    th = st + ang * np.arange(ntheta + 1) / ntheta
    mesh = structured(np.linspace(ri, ro, nr + 1), r_mid * th, polar_plane_surface(r_mid))
    s = mesh.node_sets
    sets = dict(s, inner=s["u0"], outer=s["u1"], start=s["v0"], end=s["v1"])
    return _snapped(mesh, sets)


def cylindrical_panel(radius: float, length: float, angle: float, n_axial: int, n_circ: int,
                      axis: str = "x") -> ShellMesh:
    """Cylindrical panel of ``radius`` about ``axis``, axial coordinate 0..length, arc 0..angle [rad].

    For ``axis="x"``: ``R = (x, radius sin(phi), radius cos(phi))``, phi measured from +z toward +y
    (other axes by cyclic permutation, see :func:`cylinder_surface`). Chart ``(x, radius * phi)``
    [m]; normal outward radial. Node sets (ordered): ``x0`` (axial = 0, increasing phi), ``x1``
    (axial = length), ``phi0`` (phi = 0, increasing axial coordinate), ``phi1`` (phi = angle),
    plus those of :func:`structured`. ``angle`` [rad] in (0, 2 pi].
    """
    R = require_positive("radius", radius)
    L = require_positive("length", length)
    ang = _angle("angle", angle)
    n_axial, n_circ = require_count("n_axial", n_axial), require_count("n_circ", n_circ)
    surf = cylinder_surface(R, axis)
    mesh = structured(np.linspace(0.0, L, n_axial + 1),
                      R * ang * np.arange(n_circ + 1) / n_circ, surf)
    s = mesh.node_sets
    sets = dict(s, x0=s["u0"], x1=s["u1"], phi0=s["v0"], phi1=s["v1"])
    return _snapped(mesh, sets)


def spherical_cap(radius: float, hole_angle: float, azimuth: float, n_meridian: int,
                  n_azimuth: int) -> ShellMesh:
    """Hemisphere ``z >= 0`` of ``radius`` with a polar hole of half-angle ``hole_angle`` [rad].

    Polar angle theta in ``[hole_angle, pi/2]`` [rad] (from +z), with ``hole_angle`` in
    (0, pi/2); azimuth psi in ``[0, azimuth]`` [rad] (from +x toward +y), with ``azimuth`` in
    (0, 2 pi]. Chart ``(u, v) = (radius * theta, radius * psi)`` [m]; normal outward.
    ``n_meridian`` elements along the meridian, ``n_azimuth`` along the azimuth. Node sets
    (ordered): ``hole`` (theta = hole, increasing psi), ``equator`` (z = 0), ``az0`` (psi = 0,
    the x-z plane y = 0, from the hole down), ``az1`` (psi = azimuth; for pi/2 the y-z plane x = 0),
    plus those of :func:`structured`.
    """
    R = require_positive("radius", radius)
    hole = require_finite("hole_angle", hole_angle)
    if not 0.0 < hole < 0.5 * np.pi:
        raise InputError(f"hole_angle: must be in (0, pi/2) rad, got {hole_angle!r}")
    az = _angle("azimuth", azimuth)
    n_meridian, n_azimuth = require_count("n_meridian", n_meridian), require_count("n_azimuth", n_azimuth)
    th = hole + (0.5 * np.pi - hole) * np.arange(n_meridian + 1) / n_meridian
    th[-1] = 0.5 * np.pi
    ps = az * np.arange(n_azimuth + 1) / n_azimuth
    mesh = structured(R * th, R * ps, sphere_surface(R))
    s = mesh.node_sets
    sets = dict(s, hole=s["u0"], equator=s["u1"], az0=s["v0"], az1=s["v1"])
    return _snapped(mesh, sets)


def graded(n: int, grading: float = 1.0) -> np.ndarray:
    """``n + 1`` parameters ``t_i = g(i / n)`` from 0 to 1, ``g(x) = (G^x - 1) / (G - 1)`` with
    ``G = grading`` (1: equal steps).

    The step size grows smoothly along the line, by the factor ``G`` from the start to the end
    (in the limit of many steps; consecutive steps grow by ``G^(1/n)``). ``G`` describes the
    line, not the count: ``graded(k n, G)`` contains every point of ``graded(n, G)`` (its
    points ``k i``, bit for bit), so refining keeps the meshes nested."""
    n = require_count("n", n)
    return grading_map(np.arange(n + 1) / n, grading)


def grading_map(x: np.ndarray, grading: float = 1.0) -> np.ndarray:
    """The map ``g(x) = (G^x - 1) / (G - 1)`` of :func:`graded` at parameters ``x`` in [0, 1]
    (``G = grading`` > 0; the local step grows by ``G`` from ``x = 0`` to ``x = 1``)."""
    G = require_positive("grading", grading)
    x = np.asarray(x, dtype=float)
    if abs(G - 1.0) < 1e-12:
        return x.copy()
    t = np.expm1(x * np.log(G)) / np.expm1(np.log(G))
    return np.where(x >= 1.0, 1.0, t)
