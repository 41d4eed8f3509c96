"""Floating-frame (hybrid coordinate) bodies: the inertia shape integrals against the ANCF
shell they come from, zero modes against the engine's rigid body, the modal frequencies against
the clamped shell, and the motion of a flexible petal against the ANCF shell."""
from __future__ import annotations

import numpy as np
import pytest

import petalsim as ps
from petalsim.elements.kirchhoff import KirchhoffShell
from petalsim.errors import InputError
from petalsim.fdst.model import build_geometry, build_laminate
from petalsim.mbs.modes import natural_modes
from petalsim.mesh import rectangle
from petalsim.shell_model import ShellModel

#: Newton converged to round-off, so that two formulations of the same equations agree to 1e-10
#: (at the default tolerance each stops at its own iterate within 1e-10 per step)
TIGHT = ps.NewtonOptions(tol=1e-14, lam_rtol=1e-12, factorization_cost=1.0)


def petal(n_radial=6, n_circ=8):
    sc = ps.get_preset("default").updated({"mesh": {"petal_n_radial": n_radial, "petal_n_circ": n_circ}})
    geo = build_geometry(sc)
    mesh = geo.petal_mesh(0)
    _, nodes = geo.hinge_edge_nodes(0)
    P = geo.hinge_points(0)
    ex, ez = geo.edge_tangent(0), np.array([0.0, 0.0, 1.0])
    A = np.column_stack([ex, np.cross(ez, ex), ez])
    return KirchhoffShell(mesh, build_laminate(sc)), nodes, P, A


def mass_properties(el):
    """Mass, centre of mass and inertia about it of a shell, from its scalar mass matrix."""
    c = el.q_ref.reshape(-1, 3)
    t = np.where(np.arange(len(c)) % 3 == 0, 1.0, 0.0)
    w = el.scalar_mass_matrix @ t
    m = float(t @ w)
    com = c.T @ w / m
    C = c.copy()
    C[0::3] -= com
    U = C.T @ (el.scalar_mass_matrix @ C)
    return m, com, np.trace(U) * np.eye(3) - U


def _modal_petal(n_modes, **options):
    """A coarse petal by hybrid coordinates on a light frame: ``(element, modal body)``."""
    el, nodes, P, A = petal(3, 4)
    s = ps.System(gravity=None)
    frame = s.add_rigid_body(2e-4, np.eye(3) * 1e-6, P.mean(axis=0), orientation=A)
    s.add_hybrid_shell(frame, el, nodes, n_modes, **options)
    return el, next(b for b in s._bodies if b.kind == "hybrid")


def test_inertial_forces_are_the_ancf_shells_projected():
    """At a random state, the modal body's inertial residual equals J^T M (J a + J' v) of the
    ANCF shell it represents (J = d(ANCF coordinates)/d(R, p, eta), by differences), and its
    mass matrix J^T M J (both on the tangent space of the Euler-parameter normalization)."""
    el, body = _modal_petal(5)
    rng = np.random.default_rng(0)
    n = 12
    x = np.concatenate([0.1 * rng.normal(size=3), rng.normal(size=4), 1e-3 * rng.normal(size=5)])
    x[3:7] /= np.linalg.norm(x[3:7])
    v, a = rng.normal(size=n), rng.normal(size=n)
    v[3:7] -= (v[3:7] @ x[3:7]) * x[3:7]
    a[3:7] -= (a[3:7] @ x[3:7] + v[3:7] @ v[3:7]) * x[3:7]
    E = lambda y: body.ancf_coordinates(y[:7], y[7:])
    h, hh = 1e-6, 1e-4
    J = np.column_stack([(E(x + h * e) - E(x - h * e)) / (2 * h) for e in np.eye(n)])
    Jdv = (E(x + hh * v) - 2 * E(x) + E(x - hh * v)) / hh ** 2
    M = el.mass_matrix
    ref = J.T @ (M @ (J @ a + Jdv))
    got = body.residual(x, v, a) - np.r_[np.zeros(7), body.omega2 * x[7:]]
    T = np.eye(n)
    T[3:7, 3:7] -= np.outer(x[3:7], x[3:7])
    assert np.abs(T @ (got - ref)).max() < 1e-8 * np.abs(ref).max()
    assert np.abs(T @ (body.mass_matrix(x) - J.T @ M @ J) @ T).max() < 1e-9 * np.abs(body.mass_matrix(x)).max()


def test_energy_and_momenta_are_the_ancf_shells():
    """Kinetic energy, linear and angular momentum of a modal body at a random state (from one
    compiled ``M v``) equal those of the ANCF shell it represents, ``1/2 sum M_ab c'_a . c'_b``,
    ``sum M_ab t_a c'_b`` and ``sum M_ab c_a x c'_b`` (scalar mass matrix, ``t`` = 1 on the
    position coefficients), to 1e-9 (the difference Jacobian)."""
    el, body = _modal_petal(5)
    rng = np.random.default_rng(4)
    x = np.concatenate([0.1 * rng.normal(size=3), rng.normal(size=4), 1e-3 * rng.normal(size=5)])
    x[3:7] /= np.linalg.norm(x[3:7])
    v = rng.normal(size=12)
    v[3:7] -= (v[3:7] @ x[3:7]) * x[3:7]
    E = lambda y: body.ancf_coordinates(y[:7], y[7:])
    h = 1e-6
    C = E(x).reshape(-1, 3)
    Cd = ((E(x + h * v) - E(x - h * v)) / (2 * h)).reshape(-1, 3)
    Ms = el.scalar_mass_matrix
    t = np.where(np.arange(len(C)) % 3 == 0, 1.0, 0.0)
    T_ref = 0.5 * float(np.sum(Cd * (Ms @ Cd)))
    P_ref = t @ (Ms @ Cd)
    L_ref = np.cross(C, Ms @ Cd).sum(axis=0)
    Pb, Lb = body.momenta(x, v)
    assert abs(body.kinetic_energy(x, v) - T_ref) <= 1e-9 * T_ref
    assert np.abs(Pb - P_ref).max() <= 1e-9 * np.abs(P_ref).max()
    assert np.abs(Lb - L_ref).max() <= 1e-9 * np.abs(L_ref).max()
    Mv = body.mass_matrix(x) @ v
    assert np.abs(body.mass_times(x, v) - Mv).max() <= 1e-12 * np.abs(Mv).max()


def test_compiled_residual_equals_the_array_form():
    """The compiled one-state residual (the Newton path) against the batched array expressions
    (checked above against the ANCF shell): equal to 1e-12 at random states, Euler parameters off
    the unit sphere and modal damping included; so are the tangents by compiled differences and
    by the batched ones (1e-9: round-off over the 1e-6 difference steps)."""
    el, body = _modal_petal(6, damping=1e-3)
    rng = np.random.default_rng(7)
    for _ in range(5):
        x, v, a = (rng.normal(size=13) for _ in range(3))
        x[7:] *= 1e-3
        ref = body.batch_residual(x[None], v[None], a[None])[0]
        assert np.abs(body.residual(x, v, a) - ref).max() <= 1e-12 * np.abs(ref).max()
        K, C = body.tangents(x, v, a)                  # the tangents: compiled and batched
        K0, C0 = body._batched_tangents(x, v, a, None, *body._fd_steps(v))
        assert np.abs(K - K0).max() <= 1e-9 * np.abs(K0).max()      # measured 2e-11
        assert np.abs(C - C0).max() <= 1e-13 * np.abs(C0).max()     # measured 1e-15


def test_zero_modes_move_as_the_engines_rigid_body():
    """A petal with no modes on a frame at its centre of mass, swung by a spring about a hinge
    line: the same hinge angle as a rigid body of the same mass and inertia, to 1e-10."""
    el, nodes, P, A = petal(3, 4)
    m, com, J_shell = mass_properties(el)
    mf, Jf = 1e-3, np.eye(3) * 1e-5
    angles = []
    for rigid in (True, False):
        s = ps.System(gravity=None)
        if rigid:
            body = s.add_rigid_body(mf + m, Jf + J_shell, com)
        else:
            body = s.add_rigid_body(mf, Jf, com)
            s.add_hybrid_shell(body, el, nodes, 0)
        hinge = s.add_revolute(s.ground, body, point=P[0], axis=P[1] - P[0])
        s.add_torsional_spring_damper(hinge, 1.7, 0.01, target_angle=0.5)
        out = s.simulate(0.3, 1e-3, output_every=10, throw=True, newton=TIGHT)
        angles.append(out.joint_angle(hinge))
    assert np.abs(angles[1] - angles[0]).max() < 1e-10
    assert angles[0].max() > 0.3


def test_locked_frame_gives_the_clamped_shells_frequencies():
    """Frame locked by a servo: the system's natural frequencies are the shell's, clamped at the
    interface (ShellModel.modes), to 1e-9; and they are the modes the body keeps."""
    el, nodes, P, A = petal()
    s = ps.System(gravity=None)
    frame = s.add_rigid_body(2e-4, np.eye(3) * 1e-6, P.mean(axis=0), orientation=A)
    s.add_hybrid_shell(frame, el, nodes, 8)
    hinge = s.add_revolute(s.ground, frame, point=P[0], axis=P[1] - P[0])
    s.add_servo(hinge, lambda t: 0.0, lambda t: 0.0, lambda t: 0.0)
    p = s.compile()
    f = natural_modes(p, p.q0, 6).frequency
    model = ShellModel.from_element(el)
    model.clamp(nodes)
    f_ref = model.modes(6)[0]
    assert np.abs(f / f_ref - 1).max() < 1e-9


def test_flexible_swing_against_the_ancf_shell():
    """A petal swung open by a spring (released over 5 ms), no damping, rho_inf = 1: the hinge
    angle of the modal body with 12 modes follows the ANCF shell's to 2% of the swing over
    0.3 s, and both keep their energy to 0.2%."""
    el, nodes, P, A = petal(3, 4)
    runs = []
    for modal in (False, True):
        s = ps.System(gravity=None)
        frame = s.add_rigid_body(2e-4, np.eye(3) * 1e-6, P.mean(axis=0), orientation=A)
        if modal:
            s.add_hybrid_shell(frame, el, nodes, 12)
        else:
            s.attach(s.add_shell(el), frame, nodes)
        hinge = s.add_revolute(s.ground, frame, point=P[0], axis=P[1] - P[0])
        s.add_torsional_spring_damper(hinge, 1.7, 0.0, target_angle=0.5, release_time=0.005)
        out = s.simulate(0.3, 1e-3, rho_inf=1.0, output_every=25, throw=True,
                         newton=ps.NewtonOptions(factorization_cost=30.0))   # not load-dependent
        runs.append((out.joint_angle(hinge), out.outputs["energy"][1:]))
    (a0, e0), (a1, e1) = runs
    assert np.abs(a1 - a0).max() < 0.02 * np.abs(a0).max()
    for e in (e0, e1):
        assert np.ptp(e) < 2e-3 * e.mean()


def test_gravity_on_a_modal_pendulum():
    """Zero modes, frame at the shell's centre of mass, a hinge on the petal's hinge line, under
    gravity: the same pendulum as the rigid body with the same mass and inertia, to 1e-10 rad."""
    el, nodes, P, A = petal(3, 4)
    m, com, J_shell = mass_properties(el)
    angles = []
    for rigid in (True, False):
        s = ps.System(gravity=(0.0, 0.0, -9.81))
        if rigid:
            body = s.add_rigid_body(1e-3 + m, np.eye(3) * 1e-5 + J_shell, com)
        else:
            body = s.add_rigid_body(1e-3, np.eye(3) * 1e-5, com)
            s.add_hybrid_shell(body, el, nodes, 0)
        hinge = s.add_revolute(s.ground, body, point=P[0], axis=P[1] - P[0])
        out = s.simulate(0.3, 1e-3, output_every=10, throw=True, newton=TIGHT)
        angles.append(out.joint_angle(hinge))
    assert np.abs(angles[1] - angles[0]).max() < 1e-10
    assert np.abs(angles[0]).max() > 0.05


def test_telescope_petal_by_hybrid_coordinates_matches_the_ancf_shell():
    """Petal A1 by servo, coarse mesh: the hybrid coordinate petal (12 modes on its hinge
    bracket) against the ANCF shell. Over 0.8 s (peak Q0 ~ 5 mm) the peak Q0 within 1% and the
    center force within 2%; over 0.4 s (~ 25 mm: the linear modes part from the nonlinear shell)
    within the required 5%; the deployed telescope's lowest frequencies within 0.5%."""
    from petalsim.fdst.model import build_model
    from petalsim.fdst.modes import modes_at_opening
    base = ps.get_preset("servo").updated({
        "servo": {"duration": 0.4}, "simulation": {"t_end": 0.5, "dt": 2e-3},
        "output": {"every": 5, "vtu_every": 0, "plots": False},
        "mesh": {"center_n": 4, "center_n_radial": 3, "petal_n_radial": 3, "petal_n_circ": 4}})
    for duration, rel in ((0.8, 0.01), (0.4, 0.05)):
        runs, freqs = [], []
        for method in ("ancf-shell", "hcm"):
            sc = base.updated({"petals": {"A1": {"method": method}}, "servo": {"duration": duration},
                               "simulation": {"t_end": duration}})
            runs.append(ps.run(sc))
            freqs.append(modes_at_opening(build_model(sc), None, 4).frequency)
        q = [np.abs(ds["q0_deformation"].values[:, 0]).max() for ds in runs]
        f = [np.abs(ds["center_force"].values).max() for ds in runs]
        assert q[1] == pytest.approx(q[0], rel=rel) and q[0] > 1e-3
        assert f[1] == pytest.approx(f[0], rel=2 * rel)
        np.testing.assert_allclose(freqs[1], freqs[0], rtol=5e-3)


# ---------------------------------------------------------------------- modal center: welds
def _center_with_bracket(modal, n_modes=12, torque=0.05):
    """The F-DST center mirror clamped on its hub, one hinge bracket bonded to its edge segment
    (ANCF: every segment node bonded; modal: welded to the segment's marker, a Craig-Bampton
    interface), a torque about the edge ramped on over 5 ms."""
    from petalsim.elements.kirchhoff import KirchhoffShell
    from petalsim.fdst.model import build_geometry, build_laminate
    from petalsim.fdst.scenario import Scenario
    sc = Scenario()
    geo = build_geometry(sc)
    s = ps.System(gravity=None)
    el = KirchhoffShell(geo.center_mesh, build_laminate(sc), quadrature=4, membrane="assumed", stabilization=0.1)
    hub = s.add_rigid_body(0.1, np.diag([1e-4] * 3), (0.0, 0.0, 0.0), name="hub")
    s.fix(hub)
    seg = geo.hinge_edge_nodes(0)[0]
    P = geo.hinge_points(0)
    ex, ez = geo.edge_tangent(0), np.array([0.0, 0.0, 1.0])
    L, m = np.linalg.norm(P[1] - P[0]), 2e-4
    br = s.add_rigid_body(m, np.eye(3) * m * L ** 2 / 12, P.mean(axis=0),
                          orientation=np.column_stack([ex, np.cross(ez, ex), ez]), name="bracket")
    if modal:
        c = s.add_hybrid_shell(hub, el, geo.hub_nodes, n_modes, damping=1e-4, markers=[seg], name="C")
    else:
        c = s.add_shell(el, damping=1e-4, name="C")
        s.attach(c, hub, geo.hub_nodes)
    weld = s.attach(c, br, seg)
    s.add_torque(br, lambda t: torque * ex * min(1.0, t / 0.005))
    return s, br, weld


def test_modal_weld_derivatives_match_finite_differences():
    from petalsim.mbs.hybrid_weld import HybridWeld
    s, br, _ = _center_with_bracket(True, n_modes=4)
    weld = next(c for c in s._constraints if isinstance(c, HybridWeld))
    rng = np.random.default_rng(3)
    x = np.zeros(len(weld.gdofs))
    x[:7] = s._body(br).q0()
    x[7:14] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    x += 0.05 * rng.standard_normal(x.size)           # a general state, Euler parameters not unit
    j = weld.jet(x, 0.0, True)
    j1 = weld.jet(x, 0.0, False)                       # the compiled first-order path
    assert np.abs(j1.val - j.val).max() <= 1e-14 * np.abs(j.val).max()
    assert np.abs(j1.jac - j.jac).max() <= 1e-14 * np.abs(j.jac).max()
    h = 1e-6
    for k in range(x.size):
        e = np.zeros(x.size)
        e[k] = h
        jp, jm = weld.jet(x + e, 0.0, True), weld.jet(x - e, 0.0, True)
        np.testing.assert_allclose((jp.val - jm.val) / (2 * h), j.jac[:, k], atol=1e-7)
        np.testing.assert_allclose((jp.jac - jm.jac) / (2 * h), j.hess[:, :, k], atol=1e-6)
    assert np.abs(weld.jet(np.r_[s._body(br).q0(), 0, 0, 0, 1, 0, 0, 0, np.zeros(weld.jet(x, 0, False).jac.shape[1] - 14)], 0.0, False).val).max() < 1e-15


def test_modal_center_bracket_follows_the_ancf_center():
    """The bracket's z motion under the edge torque: modal center (12 modes + 6 constraint
    modes of the bracket's segment) against the nonlinear ANCF center with the bracket bonded
    on every segment node: within 1.5% of the peak over 0.1 s (the segment moves rigidly in both;
    0.1 mm on the 2 mm laminate, where the shell is still linear: at 1 mm the modal center is
    4% softer, the method's known limit)."""
    z = {}
    for modal in (False, True):
        s, br, _ = _center_with_bracket(modal)
        out = s.simulate(0.1, 2e-4, output_every=5, check_redundancy=False)
        assert out.success
        p = out.position(br)
        z[modal] = p[:, 2] - p[0, 2]
    peak = np.abs(z[False]).max()
    assert peak > 5e-5
    assert np.abs(z[True] - z[False]).max() < 0.015 * peak


def test_telescope_center_by_hybrid_coordinates_matches_the_ancf_center():
    """Free-floating, A1 by servo in 3 s, coarse mesh: the center as a hybrid-coordinate body on
    the spacecraft (12 modes + 48 constraint modes) against the ANCF center: the center's JQ0 and
    surface RMS, A1's Q0 and the pointing deviation within 0.5% (measured 0.10%, 0.16%, 0.0001%,
    0%); the deployed telescope's lowest elastic frequencies within 0.5%. With the law 3 times
    faster (9 times the loads) the JQ0 and RMS differences grow 9 times (0.9%, 1.5%): they are the
    nonlinear ANCF center's, which the linear modes leave out."""
    from petalsim.fdst.model import build_model
    from petalsim.fdst.modes import modes_at_opening
    base = ps.get_preset("servo").updated({
        "support": "free-floating", "servo": {"duration": 3.0}, "simulation": {"t_end": 3.0, "dt": 2e-3},
        "output": {"every": 5, "vtu_every": 0, "plots": False},
        "mesh": {"center_n": 4, "center_n_radial": 3, "petal_n_radial": 3, "petal_n_circ": 4}})
    runs, freqs = [], []
    for method in ("ancf-shell", "hcm"):
        sc = base.updated({"center": {"method": method}})
        runs.append(ps.run(sc))
        assert runs[-1].attrs["status"] == "completed"
        freqs.append(modes_at_opening(build_model(sc), None, 10).frequency)
    for name, sel in (("jq0_deformation", {"petal": "A1"}), ("surface_rms", {"submirror": "C"}),
                      ("q0_deformation", {"petal": "A1"}), ("pointing_deviation", {})):
        a, b = (float(np.abs(ds[name].sel(**sel)).max()) for ds in runs)
        assert b == pytest.approx(a, rel=5e-3), name
    np.testing.assert_allclose(freqs[1][6:], freqs[0][6:], rtol=5e-3)


def test_hybrid_body_of_a_handle():
    """System.hybrid_body gives the body behind an add_hybrid_shell handle (its kind "hybrid"),
    and names the argument for any other body."""
    s = ps.System(gravity=None)
    mesh = rectangle(0.4, 0.2, 2, 1)
    el = ps.KirchhoffShell(mesh, ps.Laminate.isotropic(70e9, 0.3, 2700.0, 2e-3))
    frame = s.add_rigid_body(0.1, np.eye(3) * 1e-4, (0.0, 0.0, 0.0))
    h = s.add_hybrid_shell(frame, el, mesh.node_sets["u0"], 2)
    assert h.kind == "hybrid" and s.hybrid_body(h).n == 2
    with pytest.raises(InputError, match="^body: expected a hybrid-coordinate body, got a rigid body$"):
        s.hybrid_body(frame)
