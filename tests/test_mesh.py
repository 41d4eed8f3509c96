"""Tests of petalsim.mesh: charts, exact gradients, orientation, node sets, areas, validation."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from petalsim import mesh as M
from petalsim.fdst import mesh as FM
from petalsim.errors import InputError
from petalsim.units import DEG

F, RC, AP = 1.0, 0.175, 0.5          # F-DST: focal length, octagon circumradius, aperture radius


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------

def fd_error(surface, U, V, h):
    """Largest relative deviation of (R_u, R_v) from centred differences of R."""
    R, Ru, Rv = surface(U, V)
    fu = (surface(U + h, V)[0] - surface(U - h, V)[0]) / (2 * h)
    fv = (surface(U, V + h)[0] - surface(U, V - h)[0]) / (2 * h)
    scale = max(np.abs(Ru).max(), np.abs(Rv).max())
    return max(np.abs(fu - Ru).max(), np.abs(fv - Rv).max()) / scale


def map_error(mesh, surface):
    """Largest deviation of mesh nodes/gradients from the surface map evaluated at the chart."""
    R, Ru, Rv = surface(mesh.chart[:, 0], mesh.chart[:, 1])
    e_r = np.abs(mesh.nodes - R).max() / np.abs(R).max()
    e_g = max(np.abs(mesh.gradients[:, 0] - Ru).max(), np.abs(mesh.gradients[:, 1] - Rv).max())
    return max(e_r, e_g)


def physical_orientation(mesh):
    """min over quads of (diagonal cross product . mean nodal normal) / |diagonal cross product|."""
    p = mesh.nodes[mesh.quads]
    c = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
    n = mesh.normals()[mesh.quads].mean(axis=1)
    return np.min(np.einsum("ek,ek->e", c, n) / np.linalg.norm(c, axis=1)
                  / np.linalg.norm(n, axis=1))


def chart_angles(mesh):
    """Interior angles [deg] of every quad in the chart, (n_el, 4)."""
    c = mesh.chart[mesh.quads]
    a = np.roll(c, 1, axis=1) - c
    b = np.roll(c, -1, axis=1) - c
    cosang = np.einsum("eak,eak->ea", a, b) / np.linalg.norm(a, axis=2) / np.linalg.norm(b, axis=2)
    return np.degrees(np.arccos(np.clip(cosang, -1, 1)))


def plan_r(mesh, ids=None):
    p = mesh.nodes if ids is None else mesh.nodes[ids]
    return np.hypot(p[:, 0], p[:, 1])


def line_distance(mesh, ids, a, b):
    """Largest distance (plan view) of nodes ``ids`` from the line through a and b."""
    p = mesh.chart[ids]
    d = (b - a) / np.linalg.norm(b - a)
    w = p - a
    return np.abs(w[:, 0] * d[1] - w[:, 1] * d[0]).max()


def set_equal(ids, expected):
    return np.array_equal(np.sort(ids), np.sort(expected))


def octagon_area_exact(f, rc):
    """Exact paraboloid area over the regular octagon (8 triangles, radial integral analytic)."""
    h = rc * math.cos(math.pi / 8)
    g = lambda phi: 4 * f * f / 3 * ((1 + (h / math.cos(phi)) ** 2 / (4 * f * f)) ** 1.5 - 1)
    return 8 * quad(g, -math.pi / 8, math.pi / 8, epsabs=1e-15, epsrel=1e-14)[0]


# ---------------------------------------------------------------------------------------------
# surface maps: exact gradients
# ---------------------------------------------------------------------------------------------

SURFACES = {
    "polar_plane": (M.polar_plane_surface(8.0), (6.0, 10.0), (-20.0, 40.0)),
    "cylinder_x": (M.cylinder_surface(100.0, "x"), (0.0, 200.0), (0.0, 160.0)),
    "cylinder_y": (M.cylinder_surface(3.0, "y"), (0.0, 5.0), (-5.0, 5.0)),
    "cylinder_z": (M.cylinder_surface(3.0, "z"), (0.0, 5.0), (-5.0, 5.0)),
    "sphere": (M.sphere_surface(10.0), (3.1, 15.7), (0.0, 15.7)),
    "paraboloid": (M.paraboloid_surface(F), (-0.5, 0.5), (-0.5, 0.5)),
}


@pytest.mark.parametrize("name", sorted(SURFACES))
def test_surface_gradients_match_centred_differences(name):
    surf, (u0, u1), (v0, v1) = SURFACES[name]
    rng = np.random.default_rng(1)
    U = rng.uniform(u0, u1, 50)
    V = rng.uniform(v0, v1, 50)
    h = 1e-5 * max(u1 - u0, v1 - v0)
    assert fd_error(surf, U, V, h) < 1e-6


GENERATED = {
    "rectangle": (lambda: M.rectangle(10.0, 1.0, 8, 2), M.paraboloid_surface(1e300)),  # plane
    "annulus": (lambda: M.annular_sector(6.0, 10.0, 360 * DEG, 4, 24), M.polar_plane_surface(8.0)),
    "annulus_part": (lambda: M.annular_sector(1.0, 2.0, 60 * DEG, 3, 5, start=-30 * DEG),
                     M.polar_plane_surface(1.5)),
    "cylinder": (lambda: M.cylindrical_panel(100.0, 200.0, 90 * DEG, 6, 8), M.cylinder_surface(100.0)),
    "cylinder_z": (lambda: M.cylindrical_panel(2.0, 3.0, 120 * DEG, 3, 4, axis="z"),
                   M.cylinder_surface(2.0, "z")),
    "hemisphere": (lambda: M.spherical_cap(10.0, 18 * DEG, 90 * DEG, 8, 8), M.sphere_surface(10.0)),
    "octagon": (lambda: FM.paraboloid_octagon(F, RC, 4), M.paraboloid_surface(F)),
    "petal0": (lambda: FM.paraboloid_petal(F, RC, AP, 6, 4, 0), M.paraboloid_surface(F)),
    "petal5": (lambda: FM.paraboloid_petal(F, RC, AP, 5, 6, 5), M.paraboloid_surface(F)),
}


@pytest.mark.parametrize("name", sorted(GENERATED))
def test_mesh_nodes_and_gradients_are_the_surface_map_at_the_chart(name):
    make, surf = GENERATED[name]
    mesh = make()
    assert map_error(mesh, surf) < 1e-13


@pytest.mark.parametrize("name", sorted(GENERATED))
def test_mesh_gradients_match_differences_along_chart_lines(name):
    """Nodal gradients vs centred differences of R along the chart lines of a fine mesh."""
    make, surf = GENERATED[name]
    mesh = make()
    h = 1e-6 * np.abs(mesh.chart).max()
    U, V = mesh.chart[:, 0], mesh.chart[:, 1]
    fu = (surf(U + h, V)[0] - surf(U - h, V)[0]) / (2 * h)
    fv = (surf(U, V + h)[0] - surf(U, V - h)[0]) / (2 * h)
    scale = np.abs(mesh.gradients).max()
    err = max(np.abs(fu - mesh.gradients[:, 0]).max(), np.abs(fv - mesh.gradients[:, 1]).max())
    assert err / scale < 1e-6


@pytest.mark.parametrize("name", sorted(GENERATED))
def test_quads_counter_clockwise_and_not_distorted(name):
    mesh = GENERATED[name][0]()
    assert mesh.chart_areas().min() > 0.0
    assert physical_orientation(mesh) > 0.3          # quads face along the nodal normals
    ang = chart_angles(mesh)
    assert ang.min() > 40.0 and ang.max() < 140.0
    assert np.abs(ang.sum(axis=1) - 360.0).max() < 1e-9   # convex


# ---------------------------------------------------------------------------------------------
# normals in the documented direction
# ---------------------------------------------------------------------------------------------

def test_normals_documented_directions():
    ann = M.annular_sector(6.0, 10.0, 360 * DEG, 2, 12)
    assert np.abs(ann.normals() - [0, 0, 1]).max() < 1e-14

    for axis, ia in (("x", 0), ("y", 1), ("z", 2)):
        cyl = M.cylindrical_panel(100.0, 200.0, 90 * DEG, 3, 4, axis=axis)
        radial = cyl.nodes.copy()
        radial[:, ia] = 0.0
        radial /= np.linalg.norm(radial, axis=1, keepdims=True)
        assert np.abs(cyl.normals() - radial).max() < 1e-14

    sph = M.spherical_cap(10.0, 18 * DEG, 90 * DEG, 4, 4)
    assert np.abs(sph.normals() - sph.nodes / 10.0).max() < 1e-14

    for mesh in (FM.paraboloid_octagon(F, RC, 3), FM.paraboloid_petal(F, RC, AP, 3, 4, 3)):
        x, y = mesh.nodes[:, 0], mesh.nodes[:, 1]
        n = np.column_stack([-x / (2 * F), -y / (2 * F), np.ones_like(x)])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        assert np.abs(mesh.normals() - n).max() < 1e-14


def test_cylinder_angle_measured_from_z_toward_y():
    cyl = M.cylindrical_panel(100.0, 200.0, 90 * DEG, 2, 4)
    assert np.abs(cyl.nodes[cyl.node_sets["phi0"]] - np.column_stack(
        [np.linspace(0, 200, 3), np.zeros(3), np.full(3, 100.0)])).max() < 1e-12
    assert np.abs(cyl.nodes[cyl.node_sets["phi1"]][:, [1, 2]] - [100.0, 0.0]).max() == 0.0
    assert np.abs(cyl.nodes[cyl.node_sets["x0"], 0]).max() == 0.0
    assert np.abs(cyl.nodes[cyl.node_sets["x1"], 0] - 200.0).max() == 0.0
    # chart v is arc length: nodal dR/dv are unit vectors
    assert np.abs(np.linalg.norm(cyl.gradients[:, 1], axis=1) - 1.0).max() < 1e-14


# ---------------------------------------------------------------------------------------------
# node sets
# ---------------------------------------------------------------------------------------------

def test_annular_sector_node_sets_slit_ring():
    m = M.annular_sector(6.0, 10.0, 360 * DEG, 4, 24)
    r = plan_r(m)
    s = m.node_sets
    assert set_equal(s["inner"], np.flatnonzero(np.abs(r - 6.0) < 1e-12))
    assert set_equal(s["outer"], np.flatnonzero(np.abs(r - 10.0) < 1e-12))
    assert len(s["start"]) == 5 and len(s["end"]) == 5
    assert not set(s["start"]) & set(s["end"])                   # slit: distinct nodes
    assert np.abs(m.nodes[s["start"]] - m.nodes[s["end"]]).max() < 1e-12
    assert np.abs(m.nodes[s["start"], 1]).max() == 0.0
    assert np.abs(m.nodes[s["start"], 0] - np.linspace(6, 10, 5)).max() < 1e-14
    assert m.n_nodes == 5 * 25 and m.n_elements == 4 * 24
    # ordered: inner edge by increasing theta
    th = np.unwrap(np.arctan2(m.nodes[s["inner"], 1], m.nodes[s["inner"], 0]))
    assert np.diff(th).min() > 0.26


def test_annular_sector_start_angle():
    m = M.annular_sector(1.0, 2.0, 60 * DEG, 3, 5, start=-30 * DEG)
    p = m.nodes
    th = np.degrees(np.arctan2(p[:, 1], p[:, 0]))
    assert np.abs(th[m.node_sets["start"]] + 30.0).max() < 1e-12
    assert np.abs(th[m.node_sets["end"]] - 30.0).max() < 1e-12
    assert set_equal(m.node_sets["start"], np.flatnonzero(np.abs(th + 30.0) < 1e-9))


def test_spherical_cap_node_sets_quarter_model():
    R, hole = 10.0, 18 * DEG
    m = M.spherical_cap(R, hole, 90 * DEG, 8, 6)
    p, s = m.nodes, m.node_sets
    assert np.abs(np.linalg.norm(p, axis=1) - R).max() < 1e-12
    assert p[:, 2].min() == 0.0
    assert set_equal(s["equator"], np.flatnonzero(p[:, 2] == 0.0))
    assert set_equal(s["az0"], np.flatnonzero(p[:, 1] == 0.0))        # y = 0 plane, exact
    assert set_equal(s["az1"], np.flatnonzero(p[:, 0] == 0.0))        # x = 0 plane, exact
    cos_hole = math.cos(hole)
    assert set_equal(s["hole"], np.flatnonzero(np.abs(p[:, 2] - R * cos_hole) < 1e-12))
    assert len(s["equator"]) == 7 and len(s["az0"]) == 9
    # az0 ordered from the hole down to the equator; equator from +x to +y
    assert np.diff(p[s["az0"], 2]).max() < 0
    assert np.abs(p[s["equator"][0]] - [R, 0, 0]).max() < 1e-12
    assert np.abs(p[s["equator"][-1]] - [0, R, 0]).max() < 1e-12


def test_octagon_geometry_and_node_sets():
    n = 4
    m = FM.paraboloid_octagon(F, RC, n)
    s = m.node_sets
    assert m.n_nodes == 1 + 4 * n + 4 * n * n and m.n_elements == 4 * n * n
    assert np.abs(m.nodes[s["center"]]).max() == 0.0 and len(s["center"]) == 1
    # vertices at 22.5 + 45 j degrees on the circumcircle
    v = m.nodes[s["vertices"]]
    ang = np.degrees(np.arctan2(v[:, 1], v[:, 0])) % 360
    assert np.abs(ang - (22.5 + 45 * np.arange(8))).max() < 1e-12
    assert np.abs(plan_r(m, s["vertices"]) - RC).max() < 1e-15
    apothem = RC * math.cos(math.pi / 8)
    all_edge = np.concatenate([s[f"edge{k}"] for k in range(8)])
    for k in range(8):
        e = s[f"edge{k}"]
        assert len(e) == n + 1
        d = np.array([math.cos(math.radians(45 * k)), math.sin(math.radians(45 * k))])
        # on the edge line (distance from centre along the edge normal = apothem)
        assert np.abs(m.chart[e] @ d - apothem).max() < 1e-15
        # ordered counter-clockwise from vertex k-1 to vertex k, equal spacing
        assert e[0] == s["vertices"][(k - 1) % 8] and e[-1] == s["vertices"][k]
        steps = np.linalg.norm(np.diff(m.chart[e], axis=0), axis=1)
        assert np.abs(steps - 2 * RC * math.sin(math.pi / 8) / n).max() < 1e-15
        # exactly the nodes on that edge line
        on = np.flatnonzero(np.abs(m.chart @ d - apothem) < 1e-12)
        assert set_equal(e, on)
        # edge midpoint (JQ0 for k = 0) is the node on the edge's axis
        assert np.abs(m.chart[e[n // 2]] - apothem * d).max() < 1e-15
    assert len(s["boundary"]) == 8 * n and set(s["boundary"]) == set(all_edge)
    assert np.abs(m.directions - [1, 0, 0]).max() == 0.0
    # boundary = the nodes on the octagon boundary (max over edge normals = apothem)
    normals = np.array([[math.cos(math.radians(45 * k)), math.sin(math.radians(45 * k))]
                        for k in range(8)])
    support = (m.chart @ normals.T).max(axis=1)
    assert support.max() < apothem + 1e-15
    assert set_equal(s["boundary"], np.flatnonzero(support > apothem - 1e-12))


def test_octagon_odd_n_and_unit_mesh():
    m = FM.paraboloid_octagon(F, RC, 1)
    assert m.n_nodes == 9 and m.n_elements == 4
    assert abs(m.chart_areas().sum() - 2 * math.sqrt(2) * RC ** 2) < 1e-15
    m3 = FM.paraboloid_octagon(F, RC, 3)
    assert abs(m3.chart_areas().sum() - 2 * math.sqrt(2) * RC ** 2) < 1e-15


@pytest.mark.parametrize("k", range(8))
def test_petal_node_sets(k):
    nr, nc = 5, 6
    m = FM.paraboloid_petal(F, RC, AP, nr, nc, k)
    s = m.node_sets
    assert m.n_nodes == (nr + 1) * (nc + 1) and m.n_elements == nr * nc
    r = plan_r(m)
    assert np.abs(r[s["rim"]] - AP).max() < 1e-12
    assert set_equal(s["rim"], np.flatnonzero(np.abs(r - AP) < 1e-12))
    c0 = math.radians(45 * k)
    d = np.array([math.cos(c0), math.sin(c0)])
    apothem = RC * math.cos(math.pi / 8)
    assert np.abs(m.chart[s["hinge_edge"]] @ d - apothem).max() < 1e-15
    assert set_equal(s["hinge_edge"], np.flatnonzero(np.abs(m.chart @ d - apothem) < 1e-12))
    assert (m.chart @ d).min() > apothem - 1e-15                     # all beyond the hinge line
    for name, a in (("side0", c0 - math.pi / 8), ("side1", c0 + math.pi / 8)):
        ids = s[name]
        # on the radial line at angle a, ordered hinge -> rim (r from RC to AP)
        assert line_distance(m, ids, np.zeros(2), np.array([math.cos(a), math.sin(a)])) < 1e-15
        assert np.abs(r[ids] - np.linspace(RC, AP, nr + 1)).max() < 1e-15
        assert (m.chart[ids] @ [math.cos(a), math.sin(a)]).min() > 0
    # ordered counter-clockwise (increasing polar angle relative to the petal axis)
    for name in ("hinge_edge", "rim"):
        p = m.chart[s[name]]
        rel = np.arctan2(p @ [-d[1], d[0]], p @ d)
        assert np.diff(rel).min() > 0
        assert abs(rel[0] + math.pi / 8) < 1e-14 and abs(rel[-1] - math.pi / 8) < 1e-14
    # Q0 (rim_mid) and JQ0 (hinge_mid) on the petal axis
    assert np.abs(m.chart[s["rim_mid"][0]] - AP * d).max() < 1e-15
    assert np.abs(m.chart[s["hinge_mid"][0]] - apothem * d).max() < 1e-15
    assert abs(m.nodes[s["rim_mid"][0], 2] - AP ** 2 / (4 * F)) < 1e-15
    # directions: the plan-view radial unit vector (the meridian) at any chart point
    pts = np.random.default_rng(k).uniform(0.2, 0.4, (9, 2))
    radial = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    d3 = m.direction_field(pts)
    assert m.directions is None
    assert np.abs(d3[:, :2] - radial).max() < 1e-15 and np.abs(d3[:, 2]).max() == 0.0


@pytest.mark.parametrize("k", range(1, 8))
def test_petal_k_is_petal_0_rotated(k):
    p0 = FM.paraboloid_petal(F, RC, AP, 4, 4, 0)
    pk = FM.paraboloid_petal(F, RC, AP, 4, 4, k)
    a = math.radians(45 * k)
    Q = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    rot = p0.transformed(Q)
    assert np.abs(rot.nodes - pk.nodes).max() < 1e-15
    # the plan-view chart rotates with the petal: u' = Q2 u, so dR'/du' = Q2 (Q dR/du)
    Q2 = Q[:2, :2]
    assert np.abs(p0.chart @ Q2.T - pk.chart).max() < 1e-15
    assert np.abs(np.einsum("ab,nbk->nak", Q2, rot.gradients) - pk.gradients).max() < 1e-15
    assert np.abs(rot.direction_field(p0.chart) - pk.direction_field(pk.chart)).max() < 1e-15


@pytest.mark.parametrize("n", [2, 3, 6])
def test_hinge_nodes_of_octagon_and_petal_coincide(n):
    """Rule: octagon(n).edge{k}[j] == petal(n_circ=n, k).hinge_edge[j] for j = 0..n."""
    octo = FM.paraboloid_octagon(F, RC, n)
    for k in range(8):
        nc = n if n % 2 == 0 else 2 * n          # odd n: every other petal hinge node matches
        pet = FM.paraboloid_petal(F, RC, AP, 3, nc, k)
        ph = pet.nodes[pet.node_sets["hinge_edge"]][:: nc // n]
        assert np.abs(ph - octo.nodes[octo.node_sets[f"edge{k}"]]).max() < 1e-15
        pg = pet.gradients[pet.node_sets["hinge_edge"]][:: nc // n]
        assert np.abs(pg - octo.gradients[octo.node_sets[f"edge{k}"]]).max() < 1e-15
        if n % 2 == 0:
            assert np.abs(pet.nodes[pet.node_sets["hinge_mid"]]
                          - octo.nodes[octo.node_sets[f"edge{k}"][n // 2]]).max() < 1e-15
    # petal sides of neighbouring petals coincide too (a closed mirror)
    a = FM.paraboloid_petal(F, RC, AP, 4, n + n % 2, 0)
    b = FM.paraboloid_petal(F, RC, AP, 4, n + n % 2, 1)
    assert np.abs(a.nodes[a.node_sets["side1"]] - b.nodes[b.node_sets["side0"]]).max() < 1e-15


# ---------------------------------------------------------------------------------------------
# areas
# ---------------------------------------------------------------------------------------------

def test_flat_and_cylinder_areas_exact():
    assert abs(M.rectangle(10.0, 1.0, 8, 2).element_areas().sum() - 10.0) < 1e-12
    ann = M.annular_sector(6.0, 10.0, 360 * DEG, 4, 24)
    # the chart is exact in r and theta, the area density r / r_mid bilinear: exact
    assert abs(ann.element_areas().sum() / (math.pi * (100 - 36)) - 1) < 1e-13
    part = M.annular_sector(1.0, 2.0, 60 * DEG, 3, 5, start=-30 * DEG)
    assert abs(part.element_areas().sum() / (math.pi * 3 / 6) - 1) < 1e-13
    cyl = M.cylindrical_panel(100.0, 200.0, 90 * DEG, 6, 8)
    assert abs(cyl.element_areas().sum() / (200 * 100 * math.pi / 2) - 1) < 1e-13


def test_hemisphere_area_converges():
    R, hole = 10.0, 18 * DEG
    exact = 2 * math.pi * R * R * math.cos(hole) / 4
    errs = [abs(M.spherical_cap(R, hole, 90 * DEG, n, n).element_areas().sum() / exact - 1)
            for n in (4, 8, 16)]
    assert errs[2] < 1e-3
    assert 3.5 < errs[1] / errs[2] < 4.5                      # second order
    full = M.spherical_cap(R, hole, 360 * DEG, 16, 64).element_areas().sum()
    assert abs(full / (4 * exact) - 1) < 1e-3


def test_paraboloid_area_formula():
    # numerical integral of 2 pi r sqrt(1 + r^2/(4 f^2))
    for f, a in ((1.0, 0.5), (0.3, 0.7)):
        num = quad(lambda r: 2 * math.pi * r * math.sqrt(1 + r * r / (4 * f * f)), 0, a,
                   epsabs=0, epsrel=1e-13)[0]
        assert abs(M.paraboloid_area(f, a) / num - 1) < 1e-12
    assert abs(M.paraboloid_area(1e6, 0.5) / (math.pi * 0.25) - 1) < 1e-9


def test_octagon_area():
    exact_plan = 2 * math.sqrt(2) * RC ** 2
    exact = octagon_area_exact(F, RC)
    assert exact > exact_plan
    errs = []
    for n in (2, 4, 8):
        m = FM.paraboloid_octagon(F, RC, n)
        assert abs(m.chart_areas().sum() / exact_plan - 1) < 1e-14
        errs.append(abs(m.element_areas().sum() / exact - 1))
    assert errs[2] < 2e-5 and 3.5 < errs[0] / errs[1] < 4.5 and 3.5 < errs[1] / errs[2] < 4.5


def test_full_mirror_area_converges_to_paraboloid_disk():
    exact = M.paraboloid_area(F, AP)
    exact_petal = (exact - octagon_area_exact(F, RC)) / 8
    results = []
    for n in (4, 8, 16):
        octo = FM.paraboloid_octagon(F, RC, n)
        petals = [FM.paraboloid_petal(F, RC, AP, n, n, k) for k in range(8)]
        plan = octo.chart_areas().sum() + sum(p.chart_areas().sum() for p in petals)
        area = octo.element_areas().sum() + sum(p.element_areas().sum() for p in petals)
        pet = petals[0].element_areas().sum()
        results.append((abs(plan / (math.pi * AP ** 2) - 1), abs(area / exact - 1),
                        abs(pet / exact_petal - 1)))
    plan_err, area_err, petal_err = np.array(results).T
    # rim chords: the plan area deficit is ~ (2 pi / N)^2 / 6 for N = 8 n rim segments
    N = 8 * 16
    assert abs(plan_err[2] - (1 - math.sin(2 * math.pi / N) / (2 * math.pi / N))) < 1e-6
    assert area_err[2] < 1e-3 and petal_err[2] < 1e-3
    assert 3.5 < area_err[1] / area_err[2] < 4.5 and 3.5 < plan_err[1] / plan_err[2] < 4.5


# ---------------------------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------------------------

BAD = [
    (M.annular_sector, (0.0, 10.0, 360 * DEG, 2, 8), "r_inner"),
    (M.annular_sector, (6.0, 6.0, 360 * DEG, 2, 8), "r_outer"),
    (M.annular_sector, (6.0, 10.0, 400 * DEG, 2, 8), "angle"),
    (M.annular_sector, (6.0, 10.0, 0.0, 2, 8), "angle"),
    (M.annular_sector, (6.0, 10.0, 360.0, 2, 8), "angle"),             # degrees passed by mistake
    (M.annular_sector, (6.0, 10.0, 360 * DEG, 0, 8), "nr"),
    (M.annular_sector, (6.0, 10.0, 360 * DEG, 2, 2.5), "ntheta"),
    (M.annular_sector, (6.0, 10.0, 90 * DEG, 2, 2, float("nan")), "start"),
    (M.cylindrical_panel, (-1.0, 200.0, 90 * DEG, 2, 2), "radius"),
    (M.cylindrical_panel, (100.0, 0.0, 90 * DEG, 2, 2), "length"),
    (M.cylindrical_panel, (100.0, 200.0, 361 * DEG, 2, 2), "angle"),
    (M.cylindrical_panel, (100.0, 200.0, 90 * DEG, True, 2), "n_axial"),
    (M.cylindrical_panel, (100.0, 200.0, 90 * DEG, 2, -3), "n_circ"),
    (M.cylindrical_panel, (100.0, 200.0, 90 * DEG, 2, 2, "w"), "axis"),
    (M.spherical_cap, (0.0, 18 * DEG, 90 * DEG, 2, 2), "radius"),
    (M.spherical_cap, (10.0, 90 * DEG, 90 * DEG, 2, 2), "hole_angle"),
    (M.spherical_cap, (10.0, 0.0, 90 * DEG, 2, 2), "hole_angle"),
    (M.spherical_cap, (10.0, 18.0, 90 * DEG, 2, 2), "hole_angle"),     # degrees passed by mistake
    (M.spherical_cap, (10.0, 18 * DEG, -90 * DEG, 2, 2), "azimuth"),
    (M.spherical_cap, (10.0, 18 * DEG, 90 * DEG, 0, 2), "n_meridian"),
    (M.spherical_cap, (10.0, 18 * DEG, 90 * DEG, 2, "4"), "n_azimuth"),
    (FM.paraboloid_octagon, (0.0, RC, 4), "focal_length"),
    (FM.paraboloid_octagon, (F, -RC, 4), "circum_radius"),
    (FM.paraboloid_octagon, (F, RC, 0), "n"),
    (FM.paraboloid_petal, (float("inf"), RC, AP, 4, 4), "focal_length"),
    (FM.paraboloid_petal, (F, 0.0, AP, 4, 4), "circum_radius"),
    (FM.paraboloid_petal, (F, RC, RC, 4, 4), "aperture_radius"),
    (FM.paraboloid_petal, (F, RC, AP, 0, 4), "n_radial"),
    (FM.paraboloid_petal, (F, RC, AP, 4, 5), "n_circ"),
    (FM.paraboloid_petal, (F, RC, AP, 4, 0), "n_circ"),
    (FM.paraboloid_petal, (F, RC, AP, 4, 4, 8), "k"),
    (FM.paraboloid_petal, (F, RC, AP, 4, 4, 1.0), "k"),
]


@pytest.mark.parametrize("func,args,name", BAD, ids=[f"{f.__name__}-{n}-{i}" for i, (f, a, n) in enumerate(BAD)])
def test_invalid_inputs_raise_one_line_input_error(func, args, name):
    with pytest.raises(InputError) as exc:
        func(*args)
    msg = str(exc.value)
    assert msg.startswith(name + ":") and msg.count("\n") == 0
    assert len(msg) < 200


def test_angle_errors_state_the_range_in_rad():
    with pytest.raises(InputError, match=r"^angle: must be in \(0, 2 pi\] rad, got 360\.0$"):
        M.cylindrical_panel(100.0, 200.0, 360.0, 2, 2)
    with pytest.raises(InputError, match=r"^hole_angle: must be in \(0, pi/2\) rad, got 18\.0$"):
        M.spherical_cap(10.0, 18.0, 90 * DEG, 2, 2)
    assert M.annular_sector(6.0, 10.0, 2 * math.pi, 1, 4).n_elements == 4     # a full turn is allowed


def test_rectangle_unchanged():
    m = M.rectangle(10.0, 1.0, 4, 2, origin=(1.0, -1.0))
    assert m.n_nodes == 15 and m.n_elements == 8
    assert np.abs(m.nodes[m.node_sets["u1"], 0] - 11.0).max() == 0.0
    assert np.abs(m.normals() - [0, 0, 1]).max() == 0.0
    assert abs(m.chart_areas().sum() - 10.0) < 1e-12


@pytest.mark.parametrize("n, n_radial, ratio", [(2, 1, 1.0), (4, 3, 1.5), (8, 4, 1.2)])
def test_octagon_ring_conforms_to_hub_and_octagon(n, n_radial, ratio):
    """The center mirror's O-grid: hub nodes on the hub circle, edge nodes where
    octagon_edge_points puts them (so petal hinge points are nodes of both meshes), radial lines,
    counter-clockwise quads and the exact plan-view area of the octagon minus the hub polygon."""
    rh = 0.03
    m = FM.paraboloid_octagon_ring(F, RC, rh, n, n_radial, ratio)
    s = m.node_sets
    assert m.n_elements == 8 * n * n_radial and m.n_nodes == 8 * n * (n_radial + 1)
    assert np.allclose(np.linalg.norm(m.chart[s["hub"]], axis=1), rh, rtol=0, atol=1e-15)
    for k in range(8):
        np.testing.assert_allclose(m.chart[s[f"edge{k}"]], FM.octagon_edge_points(RC, k, n), atol=1e-15)
        if n % 2 == 0:    # JQ0 at the edge midpoint, on the direction 45 k deg
            mid = m.chart[s[f"edge{k}"][n // 2]]
            assert abs(math.atan2(mid[1], mid[0]) - math.radians(45 * k) + (2 * math.pi if k > 4 else 0)) < 1e-12
    assert np.all(m.chart_areas() > 0)
    hub = m.chart[s["hub"]]
    hub_area = 0.5 * np.sum(hub[:, 0] * np.roll(hub[:, 1], -1) - np.roll(hub[:, 0], -1) * hub[:, 1])
    octagon_area = 2 * math.sqrt(2) * RC ** 2
    assert m.chart_areas().sum() == pytest.approx(octagon_area - hub_area, rel=1e-13)
    # every ray from hub to edge is radial
    ids = np.arange(m.n_nodes).reshape(n_radial + 1, 8 * n)
    ang = np.arctan2(m.chart[ids, 1], m.chart[ids, 0])
    assert np.abs(np.ptp(np.unwrap(ang, axis=0), axis=0)).max() < 1e-12
    assert np.abs(m.nodes[:, 2] - (m.chart ** 2).sum(1) / (4 * F)).max() < 1e-15


def test_graded_lines_nest_under_refinement():
    t = M.graded(3, 1.69 ** 3)
    t2 = M.graded(6, 1.69 ** 3)
    assert np.array_equal(t2[::2], t)
    np.testing.assert_allclose(np.diff(t)[1:] / np.diff(t)[:-1], 1.69, rtol=1e-12)
    np.testing.assert_allclose(M.graded(4, 1.0), [0, 0.25, 0.5, 0.75, 1.0])
