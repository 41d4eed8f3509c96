"""ANCF shell bodies in the multibody engine (element: petalsim.elements.kirchhoff).

Independent references: the rigid-plate pendulum ODE (stiff limit), the closed-form
stiffness-proportional damping ratio ``zeta = beta omega / 2``, exact conservation laws, and the
geometry of a prescribed fold.
"""
import numpy as np
from scipy.integrate import solve_ivp

import petalsim as ps
from petalsim.mbs.bodies import ShellBody
from petalsim.mesh import rectangle

AL = dict(E=70e9, nu=0.33, density=2700.0)


def _plate(lx, ly, nx, ny, thickness, origin=(0.0, 0.0)):
    mesh = rectangle(lx, ly, nx, ny, origin=origin)
    lam = ps.Laminate.isotropic(AL["E"], AL["nu"], AL["density"], thickness)
    return mesh, ps.KirchhoffShell(mesh, lam)


def test_gravity_on_a_shell_is_the_exact_weight():
    mesh, el = _plate(1.0, 0.4, 3, 2, 2e-3)
    body = ShellBody("p", el)
    g = np.array([0.3, -1.0, -9.81])
    fg = body.M @ body.gravity_vector(g)
    m = 2700.0 * 2e-3 * 0.4
    assert np.allclose(fg.reshape(-1, 3)[body.position_dofs[:, 0] // 3].sum(axis=0), m * g, rtol=1e-12)
    # virtual work of a rigid translation d is the weight times d; the first mass moment is m x_c
    d = np.array([0.1, 0.2, 0.3])
    T = np.zeros(body.n)
    T[body.position_dofs] = d
    assert np.isclose(fg @ T, m * g @ d, rtol=1e-12)
    mt, mx = body.mass_moment(body.q_ref)
    assert np.isclose(mt, m, rtol=1e-12) and np.allclose(mx / mt, [0.5, 0.2, 0.0], atol=1e-12)


def _hinged_plate(thickness, nx, L=1.0, W=0.2, rho_inf=0.8):
    mesh, el = _plate(L, W, nx, 1, thickness)
    s = ps.System(gravity=(0.0, 0.0, -9.81))
    plate = s.add_shell(el)
    hinge = s.add_revolute(s.ground, plate, points=mesh.nodes[mesh.node_sets["u0"]], axis=(0, 1, 0))
    return s, plate, hinge, mesh


def test_stiff_plate_swings_like_the_rigid_plate_pendulum():
    """5 mm aluminium plate, 1 m long, hinged on its 0.2 m edge, released horizontal.

    Reference: rigid plate, theta'' = 3 g / (2 L) cos(theta). A freely swinging hinged plate
    carries almost no bending moment (gravity and inertia loads balance at the root), so the
    flexible solution must follow the rigid one closely.
    """
    s, plate, hinge, mesh = _hinged_plate(5e-3, 4)
    out = s.simulate(0.6, 1e-3, rho_inf=0.8, output_every=20)
    assert out.success
    ref = solve_ivp(lambda t, y: [y[1], 1.5 * 9.81 * np.cos(y[0])], (0, 0.6), [0, 0], method="DOP853",
                    rtol=1e-12, atol=1e-12, dense_output=True)
    tip = out.position(plate)[:, mesh.node_sets["u1"]].mean(axis=1)
    chord_angle = np.arctan2(-tip[:, 2], tip[:, 0])
    assert np.abs(chord_angle - ref.sol(out.time)[0]).max() < 2e-3
    assert np.abs(out.joint_angle(hinge) - ref.sol(out.time)[0]).max() < 5e-3
    assert out.steps["constraint_violation"].max() < 1e-10


def test_flexible_plate_hinged_on_an_edge_is_stable_and_resolved():
    """1 mm plate (first bending mode ~1 Hz) swinging under gravity for 2 s.

    Checks: the run completes, the hinge holds (< 1e-10 m), the energy balance closes
    (rho_inf = 0.8 only dissipates the unresolved membrane/bending frequencies), the elastic
    deflection is real (> 1 cm off the rigid chord) and resolved in time (dt and dt/2 agree to
    3 % of it).
    """
    tips = []
    for dt in (2e-3, 1e-3):
        s, plate, hinge, mesh = _hinged_plate(1e-3, 6)
        out = s.simulate(2.0, dt, rho_inf=0.8, output_every=int(round(0.05 / dt)))
        assert out.success, out.message
        assert out.steps["constraint_violation"].max() < 1e-10
        X = out.position(plate)
        root = X[:, mesh.node_sets["u0"]].mean(axis=1)
        tip = X[:, mesh.node_sets["u1"]].mean(axis=1)
        mid = X[:, [3, 10]].mean(axis=1)                       # x = 0.5 m
        # deflection of the middle from the root-tip chord
        chord = (tip - root) / np.linalg.norm(tip - root, axis=1, keepdims=True)
        rel = mid - root
        defl = np.linalg.norm(rel - (rel * chord).sum(axis=1, keepdims=True) * chord, axis=1)
        tips.append(tip)
        E = out.energy
        mgL = 2700.0 * 1e-3 * 0.2 * 9.81 * 1.0
        assert np.abs(E - E[0]).max() < 1e-2 * mgL
    assert defl.max() > 0.01
    assert np.abs(tips[0] - tips[1]).max() < 0.03 * defl.max()


def test_stiffness_proportional_damping_ratio():
    """Cantilever plate with f_d = beta K q': the first mode decays with zeta = beta omega / 2."""
    mesh, el = _plate(0.3, 0.05, 4, 1, 1e-3)
    beta = 1e-3
    s = ps.System(gravity=None)
    q0 = el.q_ref.copy()
    v0 = np.zeros_like(q0)
    x = mesh.nodes[:, 0]
    v0[9 * np.arange(mesh.n_nodes) + 2] = 0.5 * (x / 0.3) ** 2          # tip-heavy velocity field
    v0[9 * np.arange(mesh.n_nodes) + 5] = 0.5 * 2 * x / 0.09           # d/du of it
    plate = s.add_shell(el, qdot0=v0, damping=beta)
    s.fix(plate, nodes="u0")
    out = s.simulate(0.6, 2.5e-4, rho_inf=1.0, output_every=1, newton=ps.NewtonOptions(projection=False))
    assert out.success
    w = out.position(plate)[:, mesh.node_sets["u1"], 2].mean(axis=1)
    t = out.time
    # peaks of the tip deflection: period and logarithmic decrement
    k = np.flatnonzero((w[1:-1] > w[:-2]) & (w[1:-1] > w[2:])) + 1
    T = np.diff(t[k]).mean()
    omega = 2 * np.pi / T
    delta = np.log(w[k[0]] / w[k[-1]]) / (len(k) - 1)
    zeta = delta / np.sqrt(4 * np.pi ** 2 + delta ** 2)
    assert abs(zeta - beta * omega / 2) < 0.05 * beta * omega / 2, (zeta, beta * omega / 2)


def test_rigid_body_and_plate_spun_up_by_internal_torque():
    """Free floating (no ground, no gravity): a hub and a plate hinged to it (rigid-ANCF revolute
    on the plate's root edge), driven by an internal joint torque.

    Linear momentum and centre of mass exact; angular momentum to < 1e-9 of the plate's angular
    momentum for a slow spin-up (generalized-alpha's angular-momentum error grows like
    rate^2 dt^2, see test_mbs_rigid).
    """
    mesh, el = _plate(1.0, 0.5, 4, 2, 2e-3, origin=(0.2, -0.25))
    s = ps.System(gravity=None)
    hub = s.add_rigid_body(10.0, np.diag([0.5, 0.4, 0.3]), (0.0, 0.0, 0.0))
    plate = s.add_shell(el)
    j = s.add_revolute(hub, plate, points=mesh.nodes[mesh.node_sets["u0"]], axis=(0, 1, 0))
    s.add_joint_torque(j, lambda t: 2e-3 * np.sin(np.pi * t) ** 2 if t < 1.0 else 0.0)
    out = s.simulate(1.5, 1e-3, rho_inf=0.9, output_every=10, newton=ps.NewtonOptions(tol=1e-11))
    assert out.success
    P, L, com = out.momentum_linear, out.momentum_angular, out.center_of_mass
    body = s._bodies[plate.index]
    Lp = np.array([body.angular_momentum(q, v) for q, v in zip(out.coordinates(plate), out.v[:, 7:])])
    scale = np.abs(Lp).max()
    assert scale > 1e-4
    assert np.abs(P).max() < 1e-14 and np.abs(com - com[0]).max() < 1e-14
    assert np.abs(L - L[0]).max() < 1e-9 * scale
    assert out.joint_angle(j)[-1] > 0.005
    assert out.steps["constraint_violation"].max() < 1e-10


def test_attached_plate_follows_its_rigid_body():
    """Plate root nodes rigidly attached (positions and slopes) to a spinning free body."""
    mesh, el = _plate(0.6, 0.2, 3, 1, 3e-3, origin=(0.1, -0.1))
    s = ps.System(gravity=None)
    w = np.array([0.0, 0.0, 2.0])
    hub = s.add_rigid_body(5.0, np.diag([0.2, 0.2, 0.3]), (0.0, 0.0, 0.0), angular_velocity=w)
    plate = s.add_shell(el, angular_velocity=w)
    s.attach(plate, hub, nodes="u0")
    out = s.simulate(1.0, 1e-3, rho_inf=0.9, output_every=50)
    assert out.success and out.steps["constraint_violation"].max() < 1e-10
    R, r = out.orientation(hub), out.position(hub)[:, None, :]
    root = out.position(plate)[:, mesh.node_sets["u0"]]
    assert np.abs(root - r - np.einsum("tij,nj->tni", R, mesh.nodes[mesh.node_sets["u0"]])).max() < 1e-10
    # rigidly spinning with the hub (centrifugal stretch only): tip follows the rotation
    tip_ref = r + np.einsum("tij,nj->tni", R, mesh.nodes[mesh.node_sets["u1"]])
    assert np.abs(out.position(plate)[:, mesh.node_sets["u1"]] - tip_ref).max() < 1e-4
    L = out.momentum_angular
    assert np.abs(L - L[0]).max() < 1e-6 * np.abs(L[0]).max()


def test_shell_to_shell_hinge_servo_fold():
    """Two plates sharing an edge (coincident nodes), free floating; a servo folds b by 0.3 rad."""
    mesh_a, el_a = _plate(0.5, 0.3, 2, 2, 2e-3)
    mesh_b, el_b = _plate(0.4, 0.3, 2, 2, 2e-3, origin=(0.5, 0.0))
    s = ps.System(gravity=None)
    a = s.add_shell(el_a)
    b = s.add_shell(el_b)
    edge = mesh_b.nodes[mesh_b.node_sets["u0"]]
    j = s.add_revolute(a, b, points=edge)
    T = 1.0
    prof = lambda t: 0.3 * (min(t / T, 1.0)) ** 3 * (10 - 15 * min(t / T, 1.0) + 6 * min(t / T, 1.0) ** 2)
    s.add_servo(j, prof)
    out = s.simulate(1.2, 1e-3, rho_inf=0.8, output_every=20)
    assert out.success
    assert np.abs(out.joint_angle(j) - [prof(t) for t in out.time]).max() < 1e-8
    assert out.steps["constraint_violation"].max() < 1e-10
    assert np.abs(out.momentum_linear).max() < 1e-13
    # geometry: the far edge of b has turned by ~0.3 rad about the hinge line relative to a
    Xa, Xb = out.position(a)[-1], out.position(b)[-1]
    na = np.cross(Xa[mesh_a.node_sets["u1"][-1]] - Xa[mesh_a.node_sets["u1"][0]],
                  Xa[mesh_a.node_sets["u0"][0]] - Xa[mesh_a.node_sets["u1"][0]])
    tb = Xb[mesh_b.node_sets["u1"]].mean(axis=0) - Xb[mesh_b.node_sets["u0"]].mean(axis=0)
    ta = Xa[mesh_a.node_sets["u1"]].mean(axis=0) - Xa[mesh_a.node_sets["u0"]].mean(axis=0)
    ang = np.arctan2(np.linalg.norm(np.cross(ta, tb)), ta @ tb)
    assert abs(ang - 0.3) < 2e-3
