"""Derivative checks of the multibody equations (reference: central finite differences).

Every Jacobian and Hessian of the engine is exact in closed form (rigid bodies, Euler
parameters) or by the Jet chain rule (joints): these tests compare them with central
differences of the functions themselves.
"""
import numpy as np
import pytest

import petalsim as ps
from petalsim.mbs.bodies import RigidBody, RigidGroup
from petalsim.mbs.rotation import G_matrix, quaternion_from_axis_angle, quaternion_left, rotation_matrix
from petalsim.mesh import rectangle

H = 1e-6


def _fd_jac(f, x, h=H):
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h
        cols.append((np.atleast_1d(f(x + e)) - np.atleast_1d(f(x - e))) / (2 * h))
    return np.array(cols).T


def _plate(origin=(0.0, 0.0), lx=1.0, ly=0.5, nx=2, ny=1):
    mesh = rectangle(lx, ly, nx, ny, origin=origin)
    lam = ps.Laminate.isotropic(70e9, 0.33, 2700.0, 2e-3)
    return mesh, ps.KirchhoffShell(mesh, lam)


def _random_state(model, rng, dq=0.02):
    q = model.q0 + dq * rng.normal(size=model.n)
    v = model.v0 + rng.normal(size=model.n)
    a = rng.normal(size=model.n)
    lam = rng.normal(size=model.m)
    return q, v, a, lam


def test_rigid_inertial_terms_match_finite_differences():
    rng = np.random.default_rng(1)
    J = np.array([[2, 0.1, 0.2], [0.1, 3, 0.3], [0.2, 0.3, 4.0]])
    b = RigidBody("b", 2.0, J, (1, 2, 3), orientation=rng.normal(size=4), velocity=(1, 0, 0),
                  angular_velocity=rng.normal(size=3))
    b.offset = 0
    g = RigidGroup([b])
    q, v, a = b.q0() + 0.01 * rng.normal(size=7), b.qd0() + 0.1 * rng.normal(size=7), rng.normal(size=7)
    f = lambda q_, v_, a_: g.inertial_force(q_, v_, a_)[0]
    K = _fd_jac(lambda x: f(x, v, a), q)
    C = _fd_jac(lambda x: f(q, x, a), v)
    M = _fd_jac(lambda x: f(q, v, x), a)
    assert np.abs(g.iteration_blocks(q, v, a, 0, 0, 1)[0] - K).max() < 1e-7
    assert np.abs(g.iteration_blocks(q, v, a, 0, 1, 0)[0] - C).max() < 1e-7
    assert np.abs(g.iteration_blocks(q, v, a, 1, 0, 0)[0] - M).max() < 1e-7
    # the rotational equations are Euler's equations: with |p| = 1, p.p' = 0 they give
    # J w_dot + w x J w = 0 for a'' satisfying G a'' = w_dot / 2
    p = b.p0
    w = np.array([0.3, -1.2, 0.7])
    Gm = G_matrix(p)
    pd = 0.5 * Gm.T @ w
    wdot = -np.linalg.solve(J, np.cross(w, J @ w))
    pdd = 0.5 * Gm.T @ wdot - 0.25 * (w @ w) * p
    qq = np.concatenate([[0, 0, 0], p])
    r = g.inertial_force(qq, np.concatenate([[0, 0, 0], pd]), np.concatenate([[0, 0, 0], pdd]))[0]
    assert np.abs(Gm @ r[3:]).max() < 1e-12


def _system_all_kinds():
    rng = np.random.default_rng(3)
    s = ps.System(gravity=(0.0, -1.0, -9.81))
    I = np.diag([0.012, 0.02, 0.03])
    b1 = s.add_rigid_body(1.0, I, (0.25, 0, 0), orientation=quaternion_from_axis_angle((1, 1, 0), 0.3),
                          angular_velocity=(0.3, 2, 0.1))
    b2 = s.add_rigid_body(1.5, I, (0.75, 0.1, 0), angular_velocity=(0.1, -3, 0.2))
    j1 = s.add_revolute(s.ground, b1, (0, 0, 0), (0, 1, 0))
    j2 = s.add_revolute(b1, b2, (0.5, 0.1, 0), (0.2, 1, 0.1))
    s.add_torsional_spring_damper(j2, 3.0, 0.2, 0.1)
    s.add_joint_torque(j1, lambda t: 0.3 * t)
    s.add_force(b2, (0.9, 0.1, 0.0), lambda t: np.array([0.1, 0.2, -0.3]))
    s.add_torque(b2, lambda t: np.array([0.05, -0.1, 0.2]), reaction_body=b1)
    mesh, el = _plate(origin=(1.0, -0.25), nx=2, ny=1)
    plate = s.add_shell(el)
    s.attach(plate, b2, nodes=[0])
    mesh2, el2 = _plate(origin=(2.0, -0.25), nx=1, ny=1)
    plate2 = s.add_shell(el2)
    edge = mesh2.node_sets["u0"]
    s.add_revolute(plate, plate2, points=mesh2.nodes[edge])
    s.add_force(plate2, mesh2.nodes[3], lambda t: np.array([0.0, 0.0, -1.0]))
    sv = s.add_revolute(b1, plate, points=mesh.nodes[mesh.node_sets["u1"]])
    s.add_servo(sv, lambda t: 0.1 * np.sin(t))
    return s, rng


def test_iteration_matrix_matches_finite_differences_of_the_residual():
    s, rng = _system_all_kinds()
    m = s.compile()
    q, v, a, lam = _random_state(m, rng, dq=1e-3)
    n = m.n
    t = 0.1

    def res(q_, v_, a_):
        r, phi = m.residual(t, q_, v_, a_, lam)
        return np.concatenate([r, phi])

    K = _fd_jac(lambda x: res(x, v, a), q)
    # the residual is linear in a and at most quadratic in v: central differences are exact
    # for any step, so a large one avoids round-off of the large elastic forces
    C = _fd_jac(lambda x: res(q, x, a), v, h=1e-2)
    M = _fd_jac(lambda x: res(q, v, x), a, h=1e-2)
    for (cm, cc, ck), ref in (((1, 0, 0), M), ((0, 1, 0), C), ((0, 0, 1), K)):
        A = m.iteration_matrix(t, q, v, a, lam, cm, cc, ck, 1.0).toarray()
        scale = np.abs(ref[:n]).max()
        assert np.abs(A[:n, :n] - ref[:n]).max() < 1e-6 * scale
        if ck:
            assert np.abs(A[n:, :n] - ref[n:]).max() < 1e-6
            assert np.abs(A[:n, n:] - A[n:, :n].T).max() == 0.0


def test_joint_fast_path_equals_jet_path_and_quad_terms_are_second_derivatives():
    s, rng = _system_all_kinds()
    m = s.compile()
    q, v, _, lam = _random_state(m, rng, dq=1e-3)
    for c, rows in zip(m.constraints, m.rows.of):
        x, xd = q[c.gdofs], v[c.gdofs]
        phi1, jac1, _ = c.evaluate(x, 0.3)
        lc = lam[rows.rows]
        phi2, jac2, hess = c.evaluate(x, 0.3, lc)
        assert np.allclose(phi1, phi2, rtol=0, atol=1e-14)
        assert np.allclose(jac1, jac2, rtol=0, atol=1e-12)
        # Jacobian and Hessian against finite differences
        Jd = np.zeros((c.m, x.size))
        np.add.at(Jd, (c.jac_rows, c.jac_cols), jac1)
        Jfd = _fd_jac(lambda y: c.evaluate(y, 0.3)[0], x)
        assert np.abs(Jd - Jfd).max() < 1e-7, c.name
        if c.hess_rows.size:
            Hd = np.zeros((x.size, x.size))
            np.add.at(Hd, (c.hess_rows, c.hess_cols), hess)

            def lamjac(y):
                jj = np.zeros((c.m, x.size))
                np.add.at(jj, (c.jac_rows, c.jac_cols), c.evaluate(y, 0.3)[1])
                return lc @ jj
            assert np.abs(Hd - _fd_jac(lamjac, x)).max() < 1e-6, c.name
        # quad terms: d^2/ds^2 Phi(x + s xd) at s = 0
        h = 1e-4
        d2 = (c.evaluate(x + h * xd, 0.3)[0] - 2 * phi1 + c.evaluate(x - h * xd, 0.3)[0]) / h ** 2
        assert np.abs(c.quad_terms(x, xd, 0.3) - d2).max() < 1e-5 * max(1.0, np.abs(d2).max()), c.name


@pytest.mark.parametrize("which", [0, 1, 2, 3])
def test_hinge_angle_gradient_and_hessian(which):
    s, rng = _system_all_kinds()
    m = s.compile()
    j = m.joints[which]
    q, _, _, _ = _random_state(m, rng, dq=1e-3)
    x = q[j.gdofs]
    th = j._raw_angle(x, True)
    th1 = j._raw_angle(x, False)
    assert abs(th.val[0] - th1.val[0]) < 1e-14
    assert np.abs(th.jac - th1.jac).max() < 1e-12
    g = _fd_jac(lambda y: j._raw_angle(y, False).val, x)[0]
    assert np.abs(th.jac[0] - g).max() < 1e-7
    Hfd = _fd_jac(lambda y: j._raw_angle(y, False).jac[0], x)
    assert np.abs(th.hess[0] - Hfd).max() < 1e-6


def test_hinge_angle_measures_rotation_about_the_axis():
    """Turning body b about the joint axis by 0.7 rad changes the hinge angle by 0.7 rad."""
    s, _ = _system_all_kinds()
    m = s.compile()
    j = m.joints[1]                          # rigid-rigid, axis (0.2, 1, 0.1) at (0.5, 0.1, 0)
    x0 = m.q0[j.gdofs]
    x = x0.copy()
    axis = rotation_matrix(x[3:7]) @ j.e_a
    pivot = np.array([0.5, 0.1, 0.0])
    Rq = quaternion_from_axis_angle(axis, 0.7)
    x[10:14] = quaternion_left(Rq) @ x[10:14]
    x[7:10] = pivot + rotation_matrix(Rq) @ (x[7:10] - pivot)
    assert np.abs(j.jet(x, 0.0, False).val).max() < 1e-14          # still a valid joint pose
    assert abs(j._raw_angle(x, False).val[0] - j._raw_angle(x0, False).val[0] - 0.7) < 1e-12
