"""Input decks for CalculiX (``ccx``) of the deployed F-DST mirror, and their results.

An independent finite-element model of the deployed, center-fixed mirror with locked hinges:
CalculiX's own 8-node shells (S8R, or S8 with a single equivalent layer), its composite shell
section, its orientations and its beam-shell knots (the locked hinges). Only the plan-view coordinates of the octagon
come from petalsim (:func:`petalsim.fdst.mesh.octagon_vertex`); every parameter is a default of
:class:`petalsim.fdst.scenario.Scenario` (see ``docs/model.md``).

Mesh: each sub-mirror is a structured grid in parameters ``(u, v)`` in ``[0, 1]^2``, ``u`` along
the octagon edge, ``v`` across (petal: hinge edge to rim, center: hub circle to edge). The
element corners are graded by a power law toward the hinge points (``u`` = hinge fractions: the
ends of the bonded line are stress singularities), toward ``u = 1/2`` and the rim (where the
1 N loads act) and toward the octagon edge; mid-side nodes sit at the parameter midpoints, every
node on the paraboloid ``z = r^2 / (4 f)``. Level ``L`` halves every parameter step of level
``L - 1``, so the corner nodes of the levels are nested.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from petalsim.errors import InputError
from petalsim.fdst.mesh import octagon_vertex
from petalsim.fdst.scenario import Scenario

GRADING_POWER = 2.0
# CalculiX reads at most 20 characters per number: 13 significant digits fit with sign and exponent
PATCH_RADIUS = 5e-3          # [m] radius of the disk a patch load is spread over
CELLS_PER_ELEMENT = 48       # sub-cells per element side when integrating a patch load


@dataclass(frozen=True)
class MirrorSpec:
    """Geometry and laminate of the deployed mirror (SI units)."""

    focal_length: float
    aperture_radius: float
    circum_radius: float
    hub_radius: float
    hinge_fractions: tuple[float, float]
    ply: dict                        # E1, E2, E3, nu12, nu13, nu23, G12, G13, G23, density
    ply_thickness: float
    ply_angles: tuple[float, ...]    # [rad], one per ply, from each sub-mirror's reference

    @classmethod
    def from_scenario(cls, sc: Scenario | None = None, shear_factor: float = 1.0,
                      thickness_poisson: bool = True) -> "MirrorSpec":
        """The scenario's mirror; ``shear_factor`` multiplies G13 and G23. The out-of-plane
        constants CalculiX's 3D expansion needs are those of a transversely isotropic ply:
        ``E3 = E2``, ``nu13 = nu12`` and ``nu23 = E2 / (2 G23) - 1`` (of the unscaled G23);
        without ``thickness_poisson`` nu13 = nu23 = 0, so that the in-plane response does not
        depend on the through-thickness stress (plane stress whatever the expansion does)."""
        sc = sc or Scenario()
        g, lam = sc.geometry, sc.laminate
        p = lam.ply_material()
        nu13, nu23 = (p.nu12, p.E2 / (2.0 * p.G23) - 1.0) if thickness_poisson else (0.0, 0.0)
        ply = dict(E1=p.E1, E2=p.E2, E3=p.E2, nu12=p.nu12, nu13=nu13, nu23=nu23,
                   G12=p.G12, G13=shear_factor * p.G13, G23=shear_factor * p.G23, density=p.density)
        return cls(g.focal_length, g.aperture_radius, 0.5 * g.center_circumdiameter, g.hub_radius,
                   tuple(g.hinge_fractions), ply, lam.ply_thickness, tuple(lam.angles))

    def lift(self, xy: np.ndarray) -> np.ndarray:
        """Plan points ``(..., 2)`` onto the paraboloid ``(..., 3)``."""
        z = (xy ** 2).sum(axis=-1) / (4.0 * self.focal_length)
        return np.concatenate([xy, z[..., None]], axis=-1)

    def normal(self, xyz: np.ndarray) -> np.ndarray:
        """Upward unit normals ``(n, 3)`` of the paraboloid at points ``(n, 3)``."""
        n = np.column_stack([-xyz[:, 0] / (2 * self.focal_length), -xyz[:, 1] / (2 * self.focal_length),
                             np.ones(len(xyz))])
        return n / np.linalg.norm(n, axis=1, keepdims=True)


# ---------------------------------------------------------------------------------------- grading
def graded_segment(n: int, toward: str) -> np.ndarray:
    """``n + 1`` parameters on ``[0, 1]`` graded by ``GRADING_POWER`` toward ``"start"``,
    ``"end"`` or ``"both"`` ends."""
    s = np.arange(n + 1) / n
    p = GRADING_POWER
    if toward == "start":
        return s ** p
    if toward == "end":
        return 1.0 - (1.0 - s) ** p
    return np.where(s <= 0.5, 0.5 * (2 * s) ** p, 1.0 - 0.5 * (2 - 2 * s) ** p)


def edge_parameters(n_quarter: int, hinge_fractions: tuple[float, float]) -> np.ndarray:
    """Corner parameters along an octagon edge: four segments split at the two hinge points and
    the edge midpoint, ``n_quarter`` elements each, graded toward the hinge points and (inside
    the hinge segment) toward the midpoint."""
    a, b = hinge_fractions
    pieces = [(0.0, a, "end"), (a, 0.5, "both"), (0.5, b, "both"), (b, 1.0, "start")]
    out = [lo + (hi - lo) * graded_segment(n_quarter, toward) for lo, hi, toward in pieces]
    return np.concatenate([out[0]] + [o[1:] for o in out[1:]])


def with_midpoints(t: np.ndarray) -> np.ndarray:
    """Corner parameters ``(n + 1,)`` -> node parameters ``(2 n + 1,)``: corners at even
    indices, element midpoints at odd ones (mid-side nodes in the middle of each element)."""
    out = np.empty(2 * len(t) - 1)
    out[0::2] = t
    out[1::2] = 0.5 * (t[:-1] + t[1:])
    return out


# ---------------------------------------------------------------------------------------- meshes
@dataclass
class ShellPart:
    """One sub-mirror: point grid ``(nu, nv, 3)`` (the ``(odd, odd)`` points are element
    centres, not nodes), node ids of the same shape (0 = no node) and the S8 connectivity
    ``(n_elements, 8)``."""

    name: str
    xyz: np.ndarray
    ids: np.ndarray
    elements: np.ndarray | None = None
    reference: str = "x"          # "meridian" (petals) or "x" (center): the 0-degree direction
    periodic: bool = False        # the center's O-grid closes in u


def petal_grid(spec: MirrorSpec, k: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Points ``(len(u), len(v), 3)`` of petal ``k``: straight lines from octagon edge ``k``
    (from vertex ``k - 1`` to vertex ``k``) to the rim arc, the rim point at the same fraction
    ``u`` of the 45-degree arc."""
    v0, v1 = octagon_vertex(spec.circum_radius, k - 1), octagon_vertex(spec.circum_radius, k)
    edge = (1 - u)[:, None] * v0 + u[:, None] * v1
    phi = np.radians(45.0 * k - 22.5 + 45.0 * u)
    rim = spec.aperture_radius * np.column_stack([np.cos(phi), np.sin(phi)])
    xy = (1 - v)[None, :, None] * edge[:, None, :] + v[None, :, None] * rim[:, None, :]
    return spec.lift(xy)


def center_grid(spec: MirrorSpec, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Points ``(8 (len(u) - 1), len(v), 3)`` of the center O-grid: rays from the hub circle to
    the octagon, edge ``k`` taking rows ``k (len(u) - 1)`` onward (vertex ``k - 1`` first)."""
    rows = []
    for k in range(8):
        v0, v1 = octagon_vertex(spec.circum_radius, k - 1), octagon_vertex(spec.circum_radius, k)
        rows.append(((1 - u)[:, None] * v0 + u[:, None] * v1)[:-1])
    edge = np.vstack(rows)
    hub = spec.hub_radius * edge / np.linalg.norm(edge, axis=1, keepdims=True)
    xy = (1 - v)[None, :, None] * hub[:, None, :] + v[None, :, None] * edge[:, None, :]
    return spec.lift(xy)


def number_nodes(shape: tuple[int, int], first: int) -> np.ndarray:
    """Ids from ``first`` for every grid point except the element centres (odd, odd); 0 there."""
    keep = ~((np.arange(shape[0]) % 2 == 1)[:, None] & (np.arange(shape[1]) % 2 == 1)[None, :])
    ids = np.zeros(shape, dtype=np.int64)
    ids[keep] = first + np.arange(keep.sum())
    return ids


def s8_elements(ids: np.ndarray, periodic: bool) -> np.ndarray:
    """S8 connectivity on the node grid: corners counter-clockwise seen from +z (v, outward,
    then u, counter-clockwise: the normal points up), then the mid-side nodes of edges 1-2,
    2-3, 3-4, 4-1."""
    g = np.vstack([ids, ids[:1]]) if periodic else ids
    out = []
    for i in range(0, g.shape[0] - 2, 2):
        for j in range(0, g.shape[1] - 2, 2):
            out.append([g[i, j], g[i, j + 2], g[i + 2, j + 2], g[i + 2, j],
                        g[i, j + 1], g[i + 1, j + 2], g[i + 2, j + 1], g[i + 1, j]])
    return np.array(out, dtype=np.int64)


@dataclass(frozen=True)
class MeshLevel:
    """Element counts of mesh level 1 (``level`` L multiplies each by ``2^(L-1)``)."""

    level: int = 1
    edge_quarter: int = 2      # elements per quarter of an octagon edge (center and petals)
    petal_radial: int = 8      # petal, hinge edge to rim (graded toward both)
    center_radial: int = 4     # center, hub to edge (graded toward the edge)

    def scaled(self, n: int) -> int:
        return n * 2 ** (self.level - 1)


def build_parts(spec: MirrorSpec, level: MeshLevel) -> list[ShellPart]:
    """The center mirror C and petals A1..A8, nodes numbered from 1, elements S8."""
    u = with_midpoints(edge_parameters(level.scaled(level.edge_quarter), spec.hinge_fractions))
    v_petal = with_midpoints(graded_segment(level.scaled(level.petal_radial), "both"))
    v_center = with_midpoints(graded_segment(level.scaled(level.center_radial), "end"))
    parts, first = [], 1
    grids = [("C", center_grid(spec, u, v_center), "x", True)]
    grids += [(f"A{k + 1}", petal_grid(spec, k, u, v_petal), "meridian", False) for k in range(8)]
    for name, xyz, reference, periodic in grids:
        ids = number_nodes(xyz.shape[:2], first)
        first = int(ids.max()) + 1
        parts.append(ShellPart(name, xyz, ids, s8_elements(ids, periodic), reference, periodic))
    for k in range(8):
        share_hinge_nodes(parts, level, k)
    return parts


def share_hinge_nodes(parts: list[ShellPart], level: MeshLevel, k: int) -> None:
    """Petal ``k``'s hinge-edge nodes between the hinge points become the center's edge-k nodes
    there (same plan parameters, so the same positions): the locked hinge joins both shells at
    these nodes, and the bracket beam through them (:func:`bracket_cards`) makes the segment
    rigid."""
    center, petal = parts[0], parts[k + 1]
    rows = hinge_rows(level)
    petal.ids[rows, 0] = center.ids[center_edge_rows(level, k, rows), -1]
    petal.elements = s8_elements(petal.ids, petal.periodic)


# ---------------------------------------------------------------------------------------- node sets
def quarter_index(level: MeshLevel, quarters: int) -> int:
    """Grid row (with mid-side nodes) of the edge point ``quarters`` quarter-segments along."""
    return 2 * quarters * level.scaled(level.edge_quarter)


def hinge_rows(level: MeshLevel) -> slice:
    """Grid rows of an edge from the first to the second hinge point, both included."""
    return slice(quarter_index(level, 1), quarter_index(level, 3) + 1)


def center_edge_rows(level: MeshLevel, k: int, rows: slice) -> np.ndarray:
    """Rows of the center O-grid for edge ``k``'s local rows ``rows`` (wrapping after edge 7)."""
    per_edge = quarter_index(level, 4)
    local = np.arange(per_edge + 1)[rows]
    return (k * per_edge + local) % (8 * per_edge)


def hinge_nodes(parts: list[ShellPart], level: MeshLevel, k: int) -> np.ndarray:
    """The nodes of the locked hinge ``k``: the center's edge-k nodes from the first to the
    second hinge point, shared with petal ``k`` (corner and mid-side nodes, in order)."""
    return parts[0].ids[center_edge_rows(level, k, hinge_rows(level)), -1]


def q0_node(parts: list[ShellPart], level: MeshLevel) -> int:
    """A1's rim midpoint Q0 (r = aperture radius on the +x axis)."""
    return int(parts[1].ids[quarter_index(level, 2), -1])


def jq0_node(parts: list[ShellPart], level: MeshLevel) -> int:
    """The center's edge-0 midpoint JQ0 (on the +x axis at the octagon's apothem)."""
    return int(parts[0].ids[quarter_index(level, 2), -1])        # edge 0 starts at row 0


def node_table(parts: list[ShellPart]) -> tuple[np.ndarray, np.ndarray]:
    """All node ids ``(n,)`` and positions ``(n, 3)``."""
    ids = np.concatenate([p.ids[p.ids > 0] for p in parts])
    xyz = np.vstack([p.xyz[p.ids > 0] for p in parts])
    ids, first = np.unique(ids, return_index=True)      # shared hinge nodes once
    return ids, xyz[first]


# ---------------------------------------------------------------------------------------- patch load
def s8_shape(xi: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """Serendipity shape functions ``(n, 8)`` (corners, then mid-sides 1-2, 2-3, 3-4, 4-1)."""
    cx, cy = np.array([-1, 1, 1, -1]), np.array([-1, -1, 1, 1])
    x, y = xi[:, None], eta[:, None]
    corner = 0.25 * (1 + cx * x) * (1 + cy * y) * (cx * x + cy * y - 1)
    mid = np.column_stack([0.5 * (1 - xi ** 2) * (1 - eta), 0.5 * (1 + xi) * (1 - eta ** 2),
                           0.5 * (1 - xi ** 2) * (1 + eta), 0.5 * (1 - xi) * (1 - eta ** 2)])
    return np.hstack([corner, mid])


def cell_points(cells: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """2 x 2 Gauss points of ``cells x cells`` sub-cells of ``[-1, 1]^2``: xi, eta, weight."""
    g = np.array([-1.0, 1.0]) / np.sqrt(3.0)
    h = 2.0 / cells
    c = -1.0 + h * (np.arange(cells) + 0.5)
    t = (c[:, None] + 0.5 * h * g[None, :]).ravel()
    xi, eta = np.meshgrid(t, t, indexing="ij")
    return xi.ravel(), eta.ravel(), np.full(xi.size, 0.25 * h * h)


def patch_forces(part: ShellPart, centre: np.ndarray, radius: float = PATCH_RADIUS) -> dict[int, float]:
    """Nodal forces along z [N] of 1 N spread uniformly over the part's surface within
    ``radius`` of ``centre`` (work-consistent: the sum of force times displacement is the
    disk's mean displacement per newton)."""
    xyz = {int(i): x for i, x in zip(part.ids[part.ids > 0], part.xyz[part.ids > 0])}
    xi, eta, w = cell_points(CELLS_PER_ELEMENT)
    N = s8_shape(xi, eta)
    h = 1e-6
    dN_xi = (s8_shape(xi + h, eta) - s8_shape(xi - h, eta)) / (2 * h)
    dN_eta = (s8_shape(xi, eta + h) - s8_shape(xi, eta - h)) / (2 * h)
    forces: dict[int, float] = {}
    for element in part.elements:
        X = np.array([xyz[int(n)] for n in element])
        size = np.linalg.norm(X.max(axis=0) - X.min(axis=0))
        if np.linalg.norm(X - centre, axis=1).min() > radius + size:
            continue
        inside = np.linalg.norm(N @ X - centre, axis=1) < radius
        if not inside.any():
            continue
        jac = np.linalg.norm(np.cross(dN_xi @ X, dN_eta @ X), axis=1)
        nodal = (N * (w * jac * inside)[:, None]).sum(axis=0)
        for n, f in zip(element, nodal):
            forces[int(n)] = forces.get(int(n), 0.0) + float(f)
    total = sum(forces.values())
    return {n: f / total for n, f in forces.items()}


# ---------------------------------------------------------------------------------------- the deck
def fibre_frames(spec: MirrorSpec, part: ShellPart, angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Per element: the fibre direction ``(n, 3)`` of a ply at ``angle`` [rad] and the in-plane
    direction 90 degrees from it, at the element's centre (the grid's (odd, odd) point):
    the reference direction (meridian or x) projected on the tangent plane, turned by ``angle``
    about the upward normal."""
    centres = part.xyz[1::2, 1::2].reshape(-1, 3)
    n = spec.normal(centres)
    if part.reference == "meridian":
        ref = np.column_stack([centres[:, :2], np.zeros(len(centres))])
    else:
        ref = np.tile([1.0, 0.0, 0.0], (len(centres), 1))
    ref -= (ref * n).sum(axis=1, keepdims=True) * n
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    side = np.cross(n, ref)
    fibre = np.cos(angle) * ref + np.sin(angle) * side
    return fibre, np.cross(n, fibre)


def lines(rows, per_line: int = 8) -> list[str]:
    """Comma-separated values, ``per_line`` to a line (CalculiX's set and element lists)."""
    rows = list(rows)
    return [", ".join(str(x) for x in rows[i:i + per_line]) for i in range(0, len(rows), per_line)]


def material_card(name: str, ply: dict) -> list[str]:
    p = ply
    return [f"*MATERIAL, NAME={name}", "*ELASTIC, TYPE=ENGINEERING CONSTANTS",
            f"{p['E1']:.9g}, {p['E2']:.9g}, {p['E3']:.9g}, {p['nu12']:.9g}, {p['nu13']:.9g}, "
            f"{p['nu23']:.9g}, {p['G12']:.9g}, {p['G13']:.9g}",
            f"{p['G23']:.9g}", "*DENSITY", f"{p['density']:.9g}"]


def layers(spec: MirrorSpec, merge: bool) -> list[tuple[float, float]]:
    """Composite layers ``(thickness [m], angle [rad])`` bottom to top: one per ply, or with
    ``merge`` adjacent plies of one angle as one layer (the same section: CalculiX integrates
    each layer with two points through its thickness, exact for a linear elastic layer)."""
    out = []
    for angle in spec.ply_angles:
        if merge and out and out[-1][1] == angle:
            out[-1] = (out[-1][0] + spec.ply_thickness, angle)
        else:
            out.append((spec.ply_thickness, angle))
    return out


def section_cards(spec: MirrorSpec, parts: list[ShellPart], element_type: str,
                  merge_plies: bool = False) -> list[str]:
    """One rectangular *ORIENTATION per element and distinct ply angle (X' the fibres, X'-Y'
    the tangent plane) and the element's *SHELL SECTION: COMPOSITE (:func:`layers`) for S8R;
    one layer of the whole thickness for S8 (CalculiX's composite section is S8R only, and all
    plies must then share one angle)."""
    angles = sorted(set(spec.ply_angles))
    if element_type != "S8R" and len(angles) > 1:
        raise InputError("element_type: S8 takes one homogeneous layer; the plies have several angles (use S8R)")
    out, first = [], 1
    for part in parts:
        frames = [fibre_frames(spec, part, a) for a in angles]
        for e in range(len(part.elements)):
            eid = first + e
            for j, (fibre, side) in enumerate(frames):
                a, b = fibre[e], side[e]
                out += [f"*ORIENTATION, NAME=OR{eid}_{j}, SYSTEM=RECTANGULAR",
                        ", ".join(f"{x:.13g}" for x in (*a, *b))]
            out += [f"*ELSET, ELSET=S{eid}", str(eid)]
            if element_type == "S8R":
                out.append(f"*SHELL SECTION, ELSET=S{eid}, COMPOSITE")
                out += [f"{t:.9g},, PLY, OR{eid}_{angles.index(a)}" for t, a in layers(spec, merge_plies)]
            else:
                out += [f"*SHELL SECTION, ELSET=S{eid}, MATERIAL=PLY, ORIENTATION=OR{eid}_0",
                        f"{spec.ply_thickness * len(spec.ply_angles):.9g}"]
        first += len(part.elements)
    return out


def turned_ply(ply: dict) -> dict:
    """The ply's constants in axes turned 90 degrees about its normal (1 <-> 2): a 90-degree
    ply in its reference frame (``nu21 = nu12 E2 / E1``; 3 stays the normal)."""
    p = ply
    return dict(E1=p["E2"], E2=p["E1"], E3=p["E3"], nu12=p["nu12"] * p["E2"] / p["E1"], nu13=p["nu23"],
                nu23=p["nu13"], G12=p["G12"], G13=p["G23"], G23=p["G13"], density=p["density"])


def global_frame_cards(spec: MirrorSpec, parts: list[ShellPart], merge_plies: bool = False) -> list[str]:
    """The plies in two global systems: petals in a cylindrical *ORIENTATION about z (X'
    radial, Y' the hoop), the center in the global axes, each ply the 90-degree ply
    (:func:`turned_ply`, fibres along Y'). X' and Z' are not the surface's meridian and
    normal (the surface slopes up to atan(1/4)); CalculiX refers them to the shell, so these
    decks give the results of the tangent frames (:func:`section_cards`, benchmarks/README.md)."""
    if any(abs(a - np.pi / 2) > 1e-12 for a in spec.ply_angles):
        raise InputError("laminate.ply_angles: the global frames take 90-degree plies only")
    out = material_card("PLY90", turned_ply(spec.ply))
    out += ["*ORIENTATION, NAME=CYLINDER, SYSTEM=CYLINDRICAL", "0, 0, 0, 0, 0, 1",
            "*ORIENTATION, NAME=GLOBAL, SYSTEM=RECTANGULAR", "1, 0, 0, 0, 1, 0"]
    for part in parts:
        frame = "CYLINDER" if part.reference == "meridian" else "GLOBAL"
        out.append(f"*SHELL SECTION, ELSET=E{part.name}, COMPOSITE")
        out += [f"{t:.9g},, PLY90, {frame}" for t, _ in layers(spec, merge_plies)]
    return out


def geometry_cards(parts: list[ShellPart], element_type: str) -> list[str]:
    ids, xyz = node_table(parts)
    out = ["*NODE, NSET=NALL"] + [f"{i}, {x:.13g}, {y:.13g}, {z:.13g}" for i, (x, y, z) in zip(ids, xyz)]
    first = 1
    for part in parts:
        out.append(f"*ELEMENT, TYPE={element_type}, ELSET=E{part.name}")
        out += [f"{first + e}, " + ", ".join(str(n) for n in conn) for e, conn in enumerate(part.elements)]
        first += len(part.elements)
    return out


BRACKET_STIFFNESS = 1e15    # [Pa] Young's modulus of the bracket beams (5 x 5 mm, 10^4 x E1)
BRACKET_SIDE = 5e-3          # [m]


def bracket_cards(parts: list[ShellPart], level: MeshLevel, first_element: int) -> list[str]:
    """Per hinge, B32R beams through its shared nodes: the welded brackets, stiff (10^4 times
    the fibre modulus) and massless. A beam and shells meeting in a node make CalculiX join all
    their expanded nodes there in a knot, a rigid body, so the shells' rotations follow the
    beam's (a *RIGID BODY of the shell nodes would tie their reference-surface positions only:
    a line hinge, see strip_check.py)."""
    out, eid = [], first_element
    for k in range(8):
        nodes = hinge_nodes(parts, level, k)
        out.append(f"*ELEMENT, TYPE=B32R, ELSET=BRACKET{k + 1}")
        for i in range(0, len(nodes) - 2, 2):
            out.append(f"{eid}, {nodes[i]}, {nodes[i + 1]}, {nodes[i + 2]}")
            eid += 1
    out += ["*MATERIAL, NAME=BRACKET", "*ELASTIC", f"{BRACKET_STIFFNESS:.13g}, 0", "*DENSITY", "1e-06"]
    for k in range(8):
        out += [f"*BEAM SECTION, ELSET=BRACKET{k + 1}, MATERIAL=BRACKET, SECTION=RECT",
                f"{BRACKET_SIDE:.13g}, {BRACKET_SIDE:.13g}", "0, 0, 1"]
    return out


@dataclass(frozen=True)
class LoadCase:
    name: str
    forces: dict            # node id -> force along z [N]


def load_cases(parts: list[ShellPart], level: MeshLevel) -> list[LoadCase]:
    """1 N along +z at Q0 and at JQ0, each as a point load and spread over a disk."""
    q0, jq0 = q0_node(parts, level), jq0_node(parts, level)
    where = {int(i): x for i, x in zip(*node_table(parts))}
    return [LoadCase("Q0 point", {q0: 1.0}), LoadCase("Q0 patch", patch_forces(parts[1], where[q0])),
            LoadCase("JQ0 point", {jq0: 1.0}), LoadCase("JQ0 patch", patch_forces(parts[0], where[jq0]))]


def step_cards(cases: list[LoadCase], n_modes: int) -> list[str]:
    """A *FREQUENCY step, then one linear *STATIC step per load case printing U on WATCH."""
    out = ["*STEP", "*FREQUENCY", str(n_modes), "*END STEP"]
    for case in cases:
        out += ["*STEP", "*STATIC", "*CLOAD, OP=NEW"]
        out += [f"{n}, 3, {f:.13g}" for n, f in sorted(case.forces.items())]
        out += ["*NODE PRINT, NSET=WATCH", "U", "*END STEP"]
    return out


def mirror_deck(spec: MirrorSpec, level: MeshLevel, element_type: str = "S8R", n_modes: int = 8,
                merge_plies: bool = False, frames: str = "tangent") -> tuple[str, list[ShellPart], list[LoadCase]]:
    """The mirror's input deck (text), its parts and its load cases; ``frames`` "tangent"
    (:func:`section_cards`) or "global" (:func:`global_frame_cards`, S8R)."""
    parts = build_parts(spec, level)
    cases = load_cases(parts, level)
    watch = sorted({n for c in cases for n in c.forces})
    hub = parts[0].ids[:, 0]
    deck = (["*HEADING", f"F-DST deployed mirror, level {level.level}, {element_type}"]
            + geometry_cards(parts, element_type)
            + bracket_cards(parts, level, 1 + sum(len(p.elements) for p in parts))
            + ["*NSET, NSET=HUB"] + lines(hub[hub > 0]) + ["*NSET, NSET=WATCH"] + lines(watch)
            + ["*BOUNDARY", "HUB, 1, 6"] + material_card("PLY", spec.ply)
            + (section_cards(spec, parts, element_type, merge_plies) if frames == "tangent"
               else global_frame_cards(spec, parts, merge_plies))
            + step_cards(cases, n_modes))
    return "\n".join(deck) + "\n", parts, cases
