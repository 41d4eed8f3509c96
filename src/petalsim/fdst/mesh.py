"""Meshes of the F-DST mirror: the center octagon (on its hub) and the eight petals.

All lie on the paraboloid ``z = r^2 / (4 f)`` (:func:`petalsim.mesh.paraboloid_surface`) in the
plan-view chart ``(x, y)`` [m], normal upward (concave side, toward the focus). Octagon edge ``k``
(k = 0..7) is centred on the direction ``45 k`` degrees and carries petal A_{k+1}; both sides of a
hinge place their edge nodes with :func:`octagon_edge_points`, so matching subdivisions give
bit-identical positions. The geometry and its parameters are described in ``docs/model.md``.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError, require_positive
from ..mesh import ShellMesh, grid_quads, require_count, from_chart, graded, grading_map, paraboloid_surface, plane_surface

__all__ = ["octagon_vertex", "octagon_edge_points", "hinge_edge_fractions", "paraboloid_octagon", "paraboloid_octagon_ring",
           "paraboloid_petal", "meridian_directions"]


def octagon_vertex(circum_radius: float, j: int) -> np.ndarray:
    """Plan position ``(2,)`` of octagon vertex ``j`` at the polar angle ``22.5 + 45 j`` degrees."""
    a = np.radians(22.5 + 45.0 * (int(j) % 8))
    return circum_radius * np.array([np.cos(a), np.sin(a)])


def octagon_edge_points(circum_radius: float, k: int, n: int, fractions=None) -> np.ndarray:
    """Plan positions ``(n + 1, 2)`` of ``n + 1`` points on octagon edge ``k``.

    Edge ``k`` runs counter-clockwise from vertex ``k - 1`` (angle ``45 k - 22.5``) to vertex ``k``
    (angle ``45 k + 22.5``) and is centred on the direction ``45 k`` degrees. The points sit at
    ``fractions`` ``(n + 1,)`` of the edge length (default: equal spacing; see
    :func:`hinge_edge_fractions`). Both :func:`paraboloid_octagon_ring` and
    :func:`paraboloid_petal` place their edge nodes with this function, so equal fractions give
    bit-identical positions.
    """
    v0, v1 = octagon_vertex(circum_radius, k - 1), octagon_vertex(circum_radius, k)
    t = (np.arange(n + 1) / n if fractions is None else np.asarray(fractions, dtype=float))[:, None]
    return (1.0 - t) * v0 + t * v1


def hinge_edge_fractions(n: int, hinge_fractions=(0.25, 0.75), grading: float = 1.0) -> np.ndarray:
    """``n + 1`` positions along an octagon edge (fractions of its length, 0 to 1) refined toward
    the two hinge points.

    The hinge points ``f0 < f1`` split the edge into the free end ``[0, f0]``, the bonded segment
    ``[f0, f1]`` (where the hinge bracket holds the edge) and the free end ``[f1, 1]``, with
    ``f0 n``, ``(f1 - f0) n`` and ``(1 - f1) n`` steps (whole numbers). In each free end the steps
    grow away from the hinge point by the factor ``grading`` (:func:`petalsim.mesh.graded`); the
    bonded segment is split at its middle and each half is graded likewise from its hinge point,
    so the finest steps sit at the segment's ends, where a shell bonded along a line bends
    singularly, and the segment's middle is a node when its step count is even. ``grading`` = 1
    gives equal steps. The fractions depend on the counts only through ``i / n``: the same edge
    with ``k n`` steps contains these points bit for bit (nested refinement).
    """
    n = require_count("n", n)
    f0, f1 = (float(f) for f in hinge_fractions)
    j0, j1 = int(round(f0 * n)), int(round(f1 * n))
    if abs(f0 * n - j0) > 1e-9 or abs(f1 * n - j1) > 1e-9 or not 0 <= j0 < j1 <= n:
        raise InputError(f"hinge_fractions: {f0:g} and {f1:g} times {n} must be whole numbers "
                         f"0 <= j0 < j1 <= {n}")
    G = float(grading)
    if abs(G - 1.0) < 1e-12:
        return np.arange(n + 1) / n
    x = np.arange(n + 1) / n
    t = np.empty(n + 1)
    mid = 0.5 * (f0 + f1)
    left, seg, right = x <= f0, (x > f0) & (x < f1), x >= f1
    t[left] = f0 - f0 * grading_map((f0 - x[left]) / f0, G) if f0 > 0 else 0.0
    t[right] = f1 + (1.0 - f1) * grading_map((x[right] - f1) / (1.0 - f1), G) if f1 < 1 else 1.0
    xs = x[seg]
    near0 = xs <= mid
    ts = np.empty_like(xs)
    h = mid - f0
    ts[near0] = f0 + h * grading_map((xs[near0] - f0) / h, G)
    ts[~near0] = f1 - h * grading_map((f1 - xs[~near0]) / h, G)
    t[seg] = ts
    t[j0], t[j1] = f0, f1
    return t


def _sector_index(name: str, k) -> int:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k <= 7:
        raise InputError(f"{name}: must be an integer in 0..7, got {k!r}")
    return int(k)


def paraboloid_octagon(focal_length: float, circum_radius: float, n: int) -> ShellMesh:
    """The F-DST center mirror: a regular octagon in plan view lifted onto ``z = r^2 / (4 f)``.

    Octagon: circumcircle ``circum_radius``, vertex ``j`` at the polar angle ``22.5 + 45 j``
    degrees, edge ``k`` (k = 0..7) between vertices ``k - 1`` and ``k``, centred on the direction
    ``45 k`` degrees (edge 0 faces +x: petal A1 is hinged there). Chart = plan view ``(x, y)`` [m]
    (see :func:`paraboloid_surface`); normal upward (concave side, toward the focus).

    Mesh: four kites (center, vertex 2q-1, vertex 2q, vertex 2q+1 for q = 0..3), each an ``n x n``
    bilinear grid, so each octagon edge has ``n`` equal segments, the center is a node of valence
    4, and there are ``4 n^2`` quads. Node sets: ``edge0``..``edge7`` (the ``n + 1`` nodes of edge
    k, ordered counter-clockwise, vertex ``k - 1`` first; for even ``n`` the edge midpoint, the
    hinge joint JQ0 of edge 0, is ``edge{k}[n // 2]``), ``center`` (the node at r = 0),
    ``vertices`` (vertex ``j`` at ``22.5 + 45 j`` degrees, j = 0..7) and ``boundary`` (all rim
    nodes counter-clockwise, starting at vertex 7). Laminate reference direction: +x.

    Hinge rule: ``paraboloid_octagon(f, rc, n).node_sets[f"edge{k}"][j]`` and
    ``paraboloid_petal(f, rc, a, nr, n, k).node_sets["hinge_edge"][j]`` have identical positions
    for j = 0..n (the petal's ``n_circ`` equal to the octagon's ``n``).
    """
    f = require_positive("focal_length", focal_length)
    rc = require_positive("circum_radius", circum_radius)
    n = require_count("n", n)
    count = 1                                        # node 0 = center
    lines = []                                       # line q: center -> vertex 2q-1, i = 1..n
    for _ in range(4):
        lines.append(np.arange(count, count + n))
        count += n
    P = [np.zeros(2)] + [None] * (count - 1)
    quads, sets = [], {}
    for q in range(4):
        va, vm, vb = (octagon_vertex(rc, 2 * q - 1), octagon_vertex(rc, 2 * q),
                      octagon_vertex(rc, 2 * q + 1))
        idx = np.empty((n + 1, n + 1), dtype=np.int64)   # [i along s (to va), j along t (to vb)]
        idx[0, 0] = 0
        idx[1:, 0] = lines[q]
        idx[0, 1:] = lines[(q + 1) % 4]
        idx[1:, 1:] = np.arange(count, count + n * n).reshape(n, n)
        P.extend([None] * (n * n))
        count += n * n
        s = np.arange(n + 1) / n
        for i in range(n + 1):                   # shared radial lines get identical values
            for j in range(n + 1):
                si, tj = s[i], s[j]
                P[idx[i, j]] = (si * (1 - tj)) * va + (si * tj) * vm + ((1 - si) * tj) * vb
        e0 = octagon_edge_points(rc, 2 * q, n)           # va -> vm along s = 1
        e1 = octagon_edge_points(rc, 2 * q + 1, n)       # vm -> vb along t = 1, s from 1 to 0
        for m in range(n + 1):
            P[idx[n, m]] = e0[m]
            P[idx[n - m, n]] = e1[m]
        sets[f"edge{2 * q}"] = idx[n, :].copy()
        sets[f"edge{2 * q + 1}"] = idx[::-1, n].copy()
        # idx[j, i] layout as (nv, nu) for grid_quads: u = s (index i), v = t (index j)
        quads.append(grid_quads(idx.T))
    chart = np.array(P)
    sets["center"] = np.array([0])
    sets["vertices"] = np.array([sets[f"edge{j}"][-1] for j in range(8)])
    sets["boundary"] = np.concatenate([sets[f"edge{k}"][:-1] for k in range(8)])
    return from_chart(chart, np.vstack(quads), paraboloid_surface(f), sets,
                      directions=np.array([1.0, 0.0, 0.0]))


def paraboloid_octagon_ring(focal_length: float, circum_radius: float, hub_radius: float,
                            n: int, n_radial: int, grading: float = 1.0, edge_fractions=None) -> ShellMesh:
    """The F-DST center mirror on its hub: the regular octagon minus the hub disk, in plan view
    lifted onto ``z = r^2 / (4 f)`` (an O-grid).

    Octagon as :func:`paraboloid_octagon` (circumradius ``circum_radius``, edge ``k`` centred on
    ``45 k`` degrees, ``n`` segments per edge with their nodes at ``edge_fractions`` ``(n + 1,)``
    of the edge, default equal, placed by :func:`octagon_edge_points`); the inner boundary is the
    hub circle ``r = hub_radius`` (the mesh conforms to it). Each of the ``8 n`` edge nodes is
    joined to the hub circle by a radial line divided into ``n_radial`` steps growing outward by
    the factor ``grading`` from the first to the last (:func:`graded`), so the elements are
    trapezoids with radial sides, ``8 n n_radial`` of them. Chart = plan view ``(x, y)`` [m];
    normal upward. Node ``j + 8 n i`` is on ring ``i`` (0 = hub) and ray ``j`` (counter-clockwise
    from vertex 7 at -22.5 degrees). Node sets: ``hub`` (ring 0, ordered counter-clockwise),
    ``edge0``..``edge7`` (``n + 1`` nodes, vertex ``k - 1`` first; for even ``n`` the midpoint,
    the hinge joint JQ0 of edge k, is ``edge{k}[n // 2]``), ``vertices`` (vertex ``j`` at
    ``22.5 + 45 j`` degrees) and ``boundary`` (the octagon, from vertex 7). Laminate reference
    direction: +x.
    """
    f = require_positive("focal_length", focal_length)
    rc = require_positive("circum_radius", circum_radius)
    rh = require_positive("hub_radius", hub_radius)
    if rh >= 0.9 * rc * np.cos(np.pi / 8):
        raise InputError(f"hub_radius: must be below 0.9 x the octagon's apothem "
                         f"({0.9 * rc * np.cos(np.pi / 8):.4g} m), got {hub_radius!r}")
    n, n_radial = require_count("n", n), require_count("n_radial", n_radial)
    E = np.vstack([octagon_edge_points(rc, k, n, edge_fractions)[:-1] for k in range(8)])  # (8 n, 2) rays
    H = rh * E / np.linalg.norm(E, axis=1, keepdims=True)
    t = graded(n_radial, grading)
    chart = ((1.0 - t)[:, None, None] * H[None] + t[:, None, None] * E[None]).reshape(-1, 2)
    m = 8 * n
    ids = np.arange((n_radial + 1) * m).reshape(n_radial + 1, m)
    nxt = np.roll(ids, -1, axis=1)
    quads = np.column_stack([ids[:-1].ravel(), ids[1:].ravel(), nxt[1:].ravel(), nxt[:-1].ravel()])
    rim = ids[-1]
    sets = {"hub": ids[0].copy(), "boundary": rim.copy()}
    for k in range(8):
        sets[f"edge{k}"] = rim[(k * n + np.arange(n + 1)) % m]
    sets["vertices"] = np.array([sets[f"edge{j}"][-1] for j in range(8)])
    return from_chart(chart, quads, paraboloid_surface(f), sets, directions=np.array([1.0, 0.0, 0.0]))


def meridian_directions(uv: np.ndarray) -> np.ndarray:
    """Plan-view radial unit vectors ``(n, 3)`` at chart points ``uv (n, 2)``: the meridian of a
    surface of revolution about z in the plan-view chart (a petal's 0-degree ply direction)."""
    uv = np.asarray(uv, dtype=float)
    r = np.linalg.norm(uv, axis=1, keepdims=True)
    return np.column_stack([uv / np.where(r > 0, r, 1.0), np.zeros(len(uv))])


def flat_petal(focal_length: float, circum_radius: float, aperture_radius: float, n_radial: int,
               n_circ: int, k: int = 0, grading: float = 1.0, height: float = 0.0,
               edge_fractions=None) -> ShellMesh:
    """Petal A_{k+1} as a flat plate: the same plan-view outline, nodes, node sets and laminate
    directions as :func:`paraboloid_petal`, on the horizontal plane ``z = height`` (the plane of
    its hinge line: the paper's ANCF plate, which ignores the curvature)."""
    return paraboloid_petal(focal_length, circum_radius, aperture_radius, n_radial, n_circ, k, grading,
                            surface=plane_surface(height), edge_fractions=edge_fractions)


def paraboloid_petal(focal_length: float, circum_radius: float, aperture_radius: float,
                     n_radial: int, n_circ: int, k: int = 0, grading: float = 1.0, surface=None,
                     edge_fractions=None) -> ShellMesh:
    """Petal A_{k+1} of the F-DST: between octagon edge ``k`` and the rim, on ``z = r^2/(4f)``.

    Plan-view region bounded by octagon edge ``k`` (see :func:`paraboloid_octagon`), the rim
    circle ``r = aperture_radius`` and the radial lines at ``45 k -+ 22.5`` degrees through the
    edge's end vertices. Chart = plan view ``(x, y)`` [m]; normal upward (concave side).

    Structured grid: hinge point ``E_j`` at the fraction ``edge_fractions[j]`` of the edge
    (default: equally spaced; :func:`octagon_edge_points`) and rim point ``A_j`` at the same
    fraction of the petal's 45-degree arc, j = 0..n_circ, joined by straight lines divided into
    ``n_radial`` parts that grow from the hinge outward by the factor ``grading`` from the first
    to the last (:func:`graded`; 1 = equal parts; exactly radial for the two sides and, with
    fractions symmetric about 1/2, the middle line).
    Node ``i + (n_radial + 1) j`` is the i-th point from the hinge on line j. ``n_circ`` must be
    even. Node sets: ``hinge_edge`` and ``rim`` (ordered counter-clockwise, side0 first),
    ``side0`` (angle ``45 k - 22.5``) and ``side1`` (``45 k + 22.5``) ordered hinge to rim,
    ``rim_mid`` (the rim node on the petal axis, Q0 for k = 0), ``hinge_mid`` (the hinge-edge
    midpoint, JQ0 for k = 0), plus ``u0/u1/v0/v1/corners`` as in :func:`structured`.
    The laminate reference direction is the local meridian at every point
    (:func:`meridian_directions`: ply angles are measured from it). Hinge nodes coincide with the
    octagon's ``edge{k}`` nodes when ``n_circ`` equals the octagon's ``n``.
    """
    f = require_positive("focal_length", focal_length)
    rc = require_positive("circum_radius", circum_radius)
    a = require_positive("aperture_radius", aperture_radius)
    if a <= rc:
        raise InputError(f"aperture_radius: must be > circum_radius = {rc!r}, got {aperture_radius!r}")
    n_radial, n_circ = require_count("n_radial", n_radial), require_count("n_circ", n_circ, 2)
    if n_circ % 2:
        raise InputError(f"n_circ: must be even (so that the rim midpoint Q0 is a node), got {n_circ!r}")
    k = _sector_index("k", k)
    frac = np.arange(n_circ + 1) / n_circ if edge_fractions is None else np.asarray(edge_fractions, float)
    if frac.shape != (n_circ + 1,):
        raise InputError(f"edge_fractions: must have n_circ + 1 = {n_circ + 1} entries, got {frac.shape}")
    E = octagon_edge_points(rc, k, n_circ, frac)                            # (nc+1, 2)
    phi = np.radians(45.0 * k - 22.5) + np.radians(45.0) * frac
    A = a * np.column_stack([np.cos(phi), np.sin(phi)])
    t = graded(n_radial, grading)[None, :, None]
    P = (1.0 - t) * E[:, None, :] + t * A[:, None, :]                       # (nc+1, nr+1, 2)
    chart = P.reshape(-1, 2)
    ids = np.arange(chart.shape[0]).reshape(n_circ + 1, n_radial + 1)
    quads = grid_quads(ids)
    mid = n_circ // 2
    sets = {"u0": ids[:, 0], "u1": ids[:, -1], "v0": ids[0, :], "v1": ids[-1, :],
            "corners": np.array([ids[0, 0], ids[0, -1], ids[-1, -1], ids[-1, 0]]),
            "hinge_edge": ids[:, 0], "rim": ids[:, -1], "side0": ids[0, :], "side1": ids[-1, :],
            "rim_mid": np.array([ids[mid, -1]]), "hinge_mid": np.array([ids[mid, 0]])}
    mesh = from_chart(chart, quads, paraboloid_surface(f) if surface is None else surface, sets)
    return mesh.with_directions(meridian_directions)
