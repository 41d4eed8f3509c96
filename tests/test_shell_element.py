"""Contract tests of the ANCF thin-shell element: exact tangent, rigid-body motion, invariance."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import petalsim as ps
from petalsim.fdst import mesh as fmesh
from petalsim.elements import acm
from petalsim.elements.kirchhoff import KirchhoffShell


def _wavy_surface(U, V):
    """A doubly curved, non-orthogonal chart map (cylinder of radius 2 with a sheared v line)."""
    R = 2.0
    th = U / R
    X = np.column_stack([R * np.sin(th), V + 0.1 * U * V, R * np.cos(th) + 0.05 * V ** 2])
    Xu = np.column_stack([np.cos(th), 0.1 * V, -np.sin(th)])
    Xv = np.column_stack([0 * U, 1 + 0.1 * U, 0.1 * V])
    return X, Xu, Xv


@pytest.fixture(scope="module")
def curved_mesh():
    return ps.mesh.structured(np.linspace(0, 1, 4), np.array([0.0, 0.4, 1.0]), _wavy_surface)


@pytest.fixture(scope="module")
def laminate():
    ply = ps.materials.T300_5208
    return ps.Laminate([(ply, 0.25e-3, a) for a in np.radians([0, 45, -30, 90])])   # unsymmetric: B != 0


def test_acm_nodality():
    """Shape function 3i+k has value/derivative 1 at its own functional and 0 at all others."""
    vals = []
    for c in acm.CORNERS:
        vals += [acm.shape(c)[0], acm.shape(c, 1, 0)[0], acm.shape(c, 0, 1)[0]]
    np.testing.assert_allclose(np.array(vals), np.eye(12), atol=1e-13)
    xi = np.random.default_rng(1).uniform(-1, 1, (20, 2))
    np.testing.assert_allclose(acm.shape(xi)[:, 0::3].sum(axis=1), 1.0, atol=1e-13)  # partition of unity


@pytest.mark.parametrize("membrane", ["assumed", "compatible"])
def test_tangent_matches_finite_differences(curved_mesh, laminate, membrane):
    el = KirchhoffShell(curved_mesh, laminate, membrane=membrane)
    rng = np.random.default_rng(0)
    q = el.q_ref + 0.05 * rng.standard_normal(el.n_dof)
    f, K = el.internal_force_and_tangent(q)
    dq = rng.standard_normal(el.n_dof)
    h = 1e-6
    dU = (el.strain_energy(q + h * dq) - el.strain_energy(q - h * dq)) / (2 * h)
    assert f @ dq == pytest.approx(dU, rel=1e-6)
    df = (el.internal_force(q + h * dq) - el.internal_force(q - h * dq)) / (2 * h)
    assert np.linalg.norm(K @ dq - df) / np.linalg.norm(df) < 1e-6
    assert abs(K - K.T).max() <= 1e-12 * abs(K).max()


@pytest.mark.parametrize("membrane", ["assumed", "compatible"])
def test_compiled_strain_energy_equals_the_reference(curved_mesh, laminate, membrane):
    """The output path's compiled strain energy against the array expressions of the reference
    (the one the tangent test above checks): equal to 1e-12."""
    el = KirchhoffShell(curved_mesh, laminate, membrane=membrane)
    q = el.q_ref + 0.05 * np.random.default_rng(1).standard_normal(el.n_dof)
    ref = el.strain_energy(q, backend="reference")
    assert ref > 0 and el.strain_energy(q, backend="numba") == pytest.approx(ref, rel=1e-12)


def _rigidly_moved(el, Q, t):
    c = el.q_ref.reshape(-1, 3) @ Q.T
    c[0::3] += t
    return c.ravel()


def test_rigid_motion_of_curved_mesh_is_stress_free(curved_mesh, laminate):
    el = KirchhoffShell(curved_mesh, laminate)
    Q = Rotation.from_euler("xyz", [0.7, -1.2, 2.1]).as_matrix()
    q = _rigidly_moved(el, Q, np.array([1.0, -2.0, 3.0]))
    f_scale = np.abs(laminate.abd).max()          # [N/m]: a force per unit strain
    assert np.abs(el.internal_force(q)).max() < 1e-12 * f_scale
    assert el.strain_energy(q) < 1e-20
    flat = KirchhoffShell(curved_mesh, laminate, curvature="ignored")
    # the flat plate is not: its reference curvature (1/2 m) acts as a bending prestress of order D/R
    assert np.abs(flat.internal_force(flat.q_ref)).max() > 0.1 * np.abs(laminate.D).max() / 2.0


def test_orientation_invariance_of_static_solution():
    """The cantilever rotated arbitrarily in space gives the same answer (1e-9 relative)."""
    iso = ps.Laminate.isotropic(E=1.2e6, nu=0.3, density=1.0, thickness=0.1)
    base = ps.mesh.rectangle(10.0, 1.0, nx=8, ny=2)
    Q = Rotation.from_euler("zyx", [0.3, 1.1, -0.8]).as_matrix()
    out = []
    for R, t in ((np.eye(3), np.zeros(3)), (Q, np.array([3.0, -1.0, 2.0]))):
        mesh = base.transformed(R, t)
        model = ps.ShellModel(mesh, iso)
        model.clamp(base.nodes_where(lambda p: np.isclose(p[:, 0], 0.0)))
        tip = base.nodes_where(lambda p: np.isclose(p[:, 0], 10.0))
        model.add_force(tip, R @ np.array([0.0, 0.4, 2.0]) / len(tip))
        res = model.solve_static(steps=5)
        out.append(res.displacement(tip)[-1] @ R)   # back in the base frame
    np.testing.assert_allclose(out[1], out[0], rtol=1e-9, atol=1e-9 * np.abs(out[0]).max())


def test_mass_matrix_gives_mass_and_inertia(curved_mesh, laminate):
    el = KirchhoffShell(curved_mesh, laminate)
    # surface area of the chart patch by a fine independent quadrature of |R_u x R_v|
    u = np.linspace(0, 1, 801)
    v = np.linspace(0, 1, 801)
    U, V = np.meshgrid(u, v)
    _, Ru, Rv = _wavy_surface(U.ravel(), V.ravel())
    area = np.trapezoid(np.trapezoid(np.linalg.norm(np.cross(Ru, Rv), axis=1).reshape(U.shape), u), v)
    # the element's cubic interpolation of this coarse 3x2 curved mesh is accurate to ~2e-4
    assert el.mass == pytest.approx(laminate.areal_density * area, rel=1e-3)
    M = el.mass_matrix
    assert abs(M - M.T).max() < 1e-14 * abs(M).max()


def test_affine_basis_nodality_and_parallelogram_equivalence():
    """Each element's functions interpolate their own nodal functional (value, d/du, d/dv) and
    no other; on a parallelogram they are the parent-square ACM functions mapped affinely."""
    corners = np.array([[[0.0, 0.0], [2.0, 0.3], [2.4, 1.5], [0.1, 1.1]],      # general quad
                        [[0.0, 0.0], [2.0, 0.5], [2.3, 1.5], [0.3, 1.0]]])     # parallelogram
    basis = acm.AffineBasis(corners)
    s = basis.local(corners)
    rows = basis.rows_at(s, acm.ROWS[:3])                       # (2, 4 corners, 3, 12)
    for e in range(2):
        F = np.concatenate([rows[e, i] for i in range(4)])       # functional x function
        np.testing.assert_allclose(F, np.eye(12), atol=1e-12)
    xi = np.random.default_rng(2).uniform(-1, 1, (7, 2))
    x, _ = basis.chart_points(xi)
    val = basis.rows_at(basis.local(x), [(0, 0)])[1, :, 0]       # parallelogram: values
    J = basis.J0[1]                                              # d(u, v)/d(xi, eta), constant
    T = np.zeros((12, 12))                                       # chart -> parent functionals
    for i in range(4):
        T[3 * i, 3 * i] = 1.0
        T[3 * i + 1:3 * i + 3, 3 * i + 1:3 * i + 3] = J.T        # d/dxi_b = sum_a J[a, b] d/du_a
    assert abs(J[0, 1] - J[1, 0]) > 0.05                         # a test that sees a transpose
    np.testing.assert_allclose(acm.shape(xi) @ T, val, atol=1e-12)


@pytest.mark.parametrize("quadrature", ["full", 3])
@pytest.mark.parametrize("membrane", ["assumed", "compatible"])
@pytest.mark.parametrize("mesh_name", ["1x1", "16x1", "4x4", "petal 2x2", "O-grid 2x1"])
def test_free_patch_has_exactly_the_six_rigid_modes(membrane, mesh_name, quadrature):
    """No spurious zero-energy modes, also for the assumed membrane on a single element and on a
    strip (without stabilization a 16 x 1 strip would have 57 in-plane mechanisms), with the
    4 x 4 and the telescope's 3 x 3 Gauss points."""
    meshes = {"1x1": lambda: ps.mesh.rectangle(1.0, 1.0, 1, 1),
              "16x1": lambda: ps.mesh.rectangle(10.0, 1.0, 16, 1),
              "4x4": lambda: ps.mesh.rectangle(1.0, 1.0, 4, 4),
              "petal 2x2": lambda: fmesh.paraboloid_petal(1.0, 0.175, 0.5, 2, 2),
              "O-grid 2x1": lambda: fmesh.paraboloid_octagon_ring(1.0, 0.175, 0.03, 2, 1)}
    lam = ps.Laminate.isotropic(E=7e10, nu=0.3, density=2700.0, thickness=0.002)
    el = KirchhoffShell(meshes[mesh_name](), lam, membrane=membrane, quadrature=quadrature)
    _, K = el.internal_force_and_tangent(el.q_ref)
    w = np.linalg.eigvalsh(K.toarray())
    assert int(np.sum(w < 1e-10 * w.max())) == 6


def _free_frequencies(el, n):
    """The ``n`` lowest free-free frequencies [Hz] of the element set (dense, generalized)."""
    import scipy.linalg as sla
    _, K = el.internal_force_and_tangent(el.q_ref)
    w = sla.eigh(K.toarray(), el.mass_matrix.toarray(), eigvals_only=True, subset_by_index=[0, n - 1])
    return np.sqrt(np.abs(w)) / (2.0 * np.pi)


def test_three_point_rule_on_the_default_petal_mesh():
    """The telescope's quadrature (scenario ``mesh.quadrature`` = 3): on petal A1's default mesh
    (6 x 8 elements, the F-DST laminate) a free petal has its six rigid-body modes and its ten
    lowest elastic frequencies within 0.1% of 6 x 6 Gauss points (the converged integral of the
    same displacement field); 2 x 2, which the scenario refuses, has spurious modes there: an
    elastic frequency a fifth of the lowest true one."""
    from petalsim.fdst.model import build_laminate
    sc = ps.Scenario()
    g = sc.geometry
    mesh = fmesh.paraboloid_petal(g.focal_length, 0.5 * g.center_circumdiameter, g.aperture_radius,
                                  6, 8, 0, 1.3 ** 6)
    lam = build_laminate(sc)
    f = {n: _free_frequencies(KirchhoffShell(mesh, lam, quadrature=n, stabilization=0.1), 16)
         for n in (2, 3, 6)}
    assert np.all(f[3][:6] < 1e-2) and f[3][6] > 50.0          # six rigid modes, then ~56 Hz
    np.testing.assert_allclose(f[3][6:], f[6][6:], rtol=1e-3)
    assert f[2][6] < 0.25 * f[6][6]


def test_fibre_direction_follows_the_meridian_at_every_point():
    """On a petal the laminate's 0-degree direction is the local meridian at each quadrature
    point (not one direction per element)."""
    mesh = fmesh.paraboloid_petal(1.0, 0.175, 0.5, 2, 2)
    el = KirchhoffShell(mesh, ps.Laminate.isotropic(E=1e9, nu=0.3, density=1.0, thickness=1e-3))
    rule = el.surface_rule(4)
    e1 = el.frames[..., 0]                                      # (n_el, nq, 3)
    radial = np.concatenate([rule.chart, np.zeros(rule.chart.shape[:-1] + (1,))], -1)
    # the meridian of z = r^2/4f: the radial direction lifted onto the tangent plane
    t = radial / np.linalg.norm(radial, axis=-1, keepdims=True)
    r = np.linalg.norm(rule.chart, axis=-1, keepdims=True)
    t = t + (r / 2.0) * np.array([0.0, 0.0, 1.0])
    t /= np.linalg.norm(t, axis=-1, keepdims=True)
    np.testing.assert_allclose(np.abs(np.sum(e1 * t, -1)), 1.0, atol=1e-12)
    assert np.ptp(np.arctan2(e1[0, :, 1], e1[0, :, 0])) > np.radians(1.0)   # varies in an element


def test_distorted_and_inverted_elements_are_refused():
    lam = ps.Laminate.isotropic(E=1e9, nu=0.3, density=1.0, thickness=1e-3)
    good = ps.mesh.rectangle(1.0, 1.0, 1, 1)
    flipped = ps.ShellMesh(good.nodes, good.chart, good.gradients, good.quads[:, ::-1])
    with pytest.raises(ps.InputError, match="inverted|degenerate"):
        KirchhoffShell(flipped, lam)
    chart = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1e-9], [0.0, 1e-9]])
    flat = ps.mesh.from_chart(chart, [[0, 1, 2, 3]], lambda U, V: (
        np.column_stack([U, V, 0 * U]), np.tile([1.0, 0, 0], (len(U), 1)), np.tile([0, 1.0, 0], (len(U), 1))))
    with pytest.raises(ps.InputError, match="element 0"):
        KirchhoffShell(flat, lam)
    for bad in ({"quadrature": "reduced"}, {"membrane": "mixed"}, {"stabilization": 0.0}):
        with pytest.raises(ps.InputError, match=next(iter(bad))):
            KirchhoffShell(good, lam, **bad)
