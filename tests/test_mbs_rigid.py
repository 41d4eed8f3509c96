"""Rigid multibody physics against independent references.

References: ``scipy.integrate.solve_ivp`` (DOP853, rtol = atol = 1e-12) on the minimal
coordinate of each mechanism; closed-form motion under constant loads; exact conservation laws.
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import petalsim as ps
from petalsim.mbs.rotation import quaternion_from_axis_angle

TIGHT = ps.NewtonOptions(tol=1e-12)


def _Ry(a):
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def _pendulum(phi0, l=0.5, m=2.0, Iyy=0.1):
    """Link hanging at angle phi0 from the downward vertical, pivot at the origin, axis y."""
    s = ps.System(gravity=(0.0, 0.0, -9.81))
    d = np.array([np.sin(phi0), 0.0, -np.cos(phi0)])
    link = s.add_rigid_body(m, np.diag([0.01, Iyy, Iyy]), l * d, orientation=_Ry(np.pi / 2 - phi0))
    hinge = s.add_revolute(s.ground, link, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    Ip = Iyy + m * l * l
    ref = solve_ivp(lambda t, y: [y[1], -m * 9.81 * l * np.sin(y[0]) / Ip], (0.0, 2.0), [phi0, 0.0],
                    method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    return s, link, hinge, ref


def test_issue_script_runs_as_written():
    system = ps.System(gravity=(0.0, 0.0, -9.81))
    link = system.add_rigid_body(mass=2.0, inertia=np.diag([0.01, 0.1, 0.1]), position=(0.5, 0.0, 0.0))
    hinge = system.add_revolute(system.ground, link, point=(0.0, 0.0, 0.0), axis=(0.0, 1.0, 0.0))
    system.add_torsional_spring_damper(hinge, stiffness=5.0, damping=0.1, target_angle=0.0)
    out = system.simulate(t_end=2.0, dt=1e-3, rho_inf=0.9, output_every=10)
    print(out.time[-1], out.joint_angle(hinge)[-1], out.position(link)[-1], out.energy[-1])
    assert out.success and out.time[-1] == 2.0 and out.time.size == 201
    # reference: I_p th'' = m g l cos(th) - k th - c th'  (th = rotation about +y from horizontal)
    ref = solve_ivp(lambda t, y: [y[1], (2 * 9.81 * 0.5 * np.cos(y[0]) - 5 * y[0] - 0.1 * y[1]) / 0.6],
                    (0, 2), [0, 0], method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    assert np.abs(out.joint_angle(hinge) - ref.sol(out.time)[0]).max() < 1e-4
    assert np.abs(out.joint_rate(hinge) - ref.sol(out.time)[1]).max() < 1e-3
    th = out.joint_angle(hinge)
    assert np.allclose(out.position(link), 0.5 * np.column_stack([np.cos(th), 0 * th, -np.sin(th)]), atol=1e-9)
    assert out.steps["constraint_violation"].max() < 1e-10
    assert out.newton_iterations.shape == (2000,) and out.newton_iterations.max() <= 12
    ds = out.to_xarray()
    assert ds["energy"].shape == (201,) and ds.attrs["status"] == "SUCCESS"


@pytest.mark.parametrize("phi0", [0.1, 2.8])
def test_pendulum_matches_minimal_coordinate_ode(phi0):
    s, link, hinge, ref = _pendulum(phi0)
    out = s.simulate(2.0, 1e-3, rho_inf=0.9, output_every=10, newton=TIGHT)
    phi = phi0 - out.joint_angle(hinge)
    err = np.abs(phi - ref.sol(out.time)[0]).max()
    assert err < 1e-4, err
    # the joint acceleration output is the ODE's right-hand side
    acc_ref = -2.0 * 9.81 * 0.5 * np.sin(ref.sol(out.time)[0]) / (0.1 + 0.5)
    assert np.abs(-out.joint_accel(hinge) - acc_ref).max() < 1e-2 * np.abs(acc_ref).max()
    assert out.steps["constraint_violation"].max() < 1e-10
    # energy of the undamped pendulum (rho_inf < 1 only damps the unresolved high frequencies)
    E = out.energy
    assert np.abs(E - E[0]).max() < 1e-4 * np.abs(out.kinetic_energy).max()


def test_pendulum_second_order_convergence():
    phi0 = 2.0
    s, link, hinge, ref = _pendulum(phi0)
    dts = np.array([4e-3, 2e-3, 1e-3])
    errs = []
    for dt in dts:
        out = s.simulate(1.0, dt, rho_inf=0.8, output_every=int(round(0.02 / dt)), newton=TIGHT)
        errs.append(np.abs(phi0 - out.joint_angle(hinge) - ref.sol(out.time)[0]).max())
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 1.8 < slope < 2.3, (slope, errs)


def test_double_pendulum_energy_drift_rho_one():
    """Undamped double pendulum (1 m links at 0.5 and 1.0 rad from the vertical), rho_inf = 1.

    With rho_inf = 1 the velocities are projected on the hidden constraints every step (see
    petalsim.solvers.consistent). The energy error of the scheme oscillates with O(dt^2)
    amplitude; its secular drift (least-squares slope times 10 s) stays below 1e-6 of the
    largest kinetic energy.
    """
    s = ps.System(gravity=(0, 0, -9.81))
    L, m = 1.0, 1.0
    I = np.diag([1e-3, m * L * L / 12, m * L * L / 12])
    a1, a2 = 0.5, 1.0
    d1, d2 = _Ry(np.pi / 2 - a1)[:, 0], _Ry(np.pi / 2 - a2)[:, 0]
    b1 = s.add_rigid_body(m, I, 0.5 * L * d1, orientation=_Ry(np.pi / 2 - a1))
    b2 = s.add_rigid_body(m, I, L * d1 + 0.5 * L * d2, orientation=_Ry(np.pi / 2 - a2))
    s.add_revolute(s.ground, b1, (0, 0, 0), (0, 1, 0))
    j2 = s.add_revolute(b1, b2, L * d1, (0, 1, 0))
    out = s.simulate(10.0, 1e-3, rho_inf=1.0, output_every=10, newton=TIGHT)
    assert out.success
    E, t = out.energy, out.time
    scale = np.abs(out.kinetic_energy).max()
    drift = abs(np.polyfit(t, E, 1)[0]) * 10.0 / scale
    assert drift < 1e-6, drift
    assert np.abs(E - E[0]).max() / scale < 2e-5
    assert out.steps["constraint_violation"].max() < 1e-10
    assert np.abs(out.joint_rate(j2)).max() > 3.0                  # a lively motion


def _two_bodies(amp, T, rate=True):
    s = ps.System(gravity=None)
    J1, J2 = np.diag([2.0, 1.5, 1.0]), np.diag([0.05, 0.2, 0.22])
    sat = s.add_rigid_body(20.0, J1, (0.0, 0.0, 0.0), orientation=quaternion_from_axis_angle((1, 2, 3), 0.4))
    arm = s.add_rigid_body(2.0, J2, (0.8, 0.1, 0.05))
    j = s.add_revolute(sat, arm, (0.4, 0.1, 0.05), (0.3, 1.0, 0.2))
    x = lambda t: min(t / T, 1.0)
    ang = lambda t: amp * x(t) ** 3 * (10 - 15 * x(t) + 6 * x(t) ** 2)
    vel = lambda t: amp * 30 * x(t) ** 2 * (1 - x(t)) ** 2 / T
    acc = lambda t: amp * 60 * x(t) * (1 - x(t)) * (1 - 2 * x(t)) / T ** 2
    if rate:
        s.add_servo(j, ang, vel, acc)
    else:
        s.add_servo(j, ang)
    return s, sat, arm, j, ang, J2


def _arm_momentum(out, arm, J2):
    A, w = out.orientation(arm), out.angular_velocity(arm)
    return 2.0 * np.cross(out.position(arm), out.velocity(arm)) + np.einsum("tij,jk,tlk,tl->ti", A, J2, A, w)


def test_free_floating_driven_hinge_conserves_momentum():
    """No ground, no gravity: a servo turns an arm on a satellite by 0.02 rad in 2 s.

    Linear momentum and the centre of mass are exact (the scheme is linear in the translational
    coordinates and the joint forces cancel); angular momentum is conserved to < 1e-9 of the
    arm's angular momentum. (Generalized-alpha is not angular-momentum conserving: the error
    grows like amplitude * dt^2, see the next test.)
    """
    s, sat, arm, j, ang, J2 = _two_bodies(0.02, 2.0)
    out = s.simulate(2.0, 1e-3, rho_inf=0.9, output_every=10,
                     newton=ps.NewtonOptions(tol=1e-14, phi_tol=1e-14))
    assert out.success
    scale = np.abs(_arm_momentum(out, arm, J2)).max()
    P, L, com = out.momentum_linear, out.momentum_angular, out.center_of_mass
    assert np.abs(P - P[0]).max() < 1e-12 * 2.0 * 0.5
    assert np.abs(com - com[0]).max() < 1e-13
    assert np.abs(L - L[0]).max() < 1e-9 * scale
    assert np.abs(out.joint_angle(j) - [ang(t) for t in out.time]).max() < 1e-8
    assert out.steps["constraint_violation"].max() < 1e-10


def test_free_floating_angular_momentum_error_is_second_order():
    errs = []
    dts = np.array([4e-3, 2e-3, 1e-3])
    for dt in dts:
        s, sat, arm, j, ang, J2 = _two_bodies(1.0, 1.0)
        out = s.simulate(1.0, dt, rho_inf=0.9, output_every=int(round(0.02 / dt)),
                         newton=ps.NewtonOptions(tol=1e-13, phi_tol=1e-13))
        L = out.momentum_angular
        errs.append(np.abs(L - L[0]).max() / np.abs(_arm_momentum(out, arm, J2)).max())
        assert np.abs(out.momentum_linear).max() < 1e-12 and np.abs(out.center_of_mass - out.center_of_mass[0]).max() < 1e-12
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 1.8 < slope < 2.3 and errs[-1] < 3e-7, (slope, errs)


def test_servo_follows_angle_and_reports_reaction_torque():
    """Single body on a fixed axis (no gravity): drive torque = I_axis theta''."""
    s = ps.System(gravity=None)
    m, d, Iyy = 3.0, 0.3, 0.05
    body = s.add_rigid_body(m, np.diag([0.04, Iyy, 0.06]), (d, 0.0, 0.0))
    j = s.add_revolute(s.ground, body, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    servo = s.add_servo(j, lambda t: 0.5 * np.sin(2 * t), lambda t: np.cos(2 * t), lambda t: -2.0 * np.sin(2 * t))
    out = s.simulate(2.0, 1e-3, rho_inf=0.8, output_every=10, newton=ps.NewtonOptions(tol=1e-12, lam_rtol=1e-9))
    assert np.array_equal(-out.multipliers(servo)[:, 0], out.joint_torque(j))
    t = out.time
    assert np.abs(out.joint_angle(j) - 0.5 * np.sin(2 * t)).max() < 1e-8
    tau_ref = (Iyy + m * d * d) * (-2.0 * np.sin(2 * t))
    # after the start-up transient of the generalized-alpha multipliers (an O(dt) oscillation
    # excited by the jerk of the prescribed motion at t = 0, decaying within ~0.1 s)
    late = t >= 0.1
    assert np.abs(out.joint_torque(j) - tau_ref)[late].max() < 1e-5 * np.abs(tau_ref).max()
    assert np.abs(out.joint_torque(j) - tau_ref).max() < 1e-2 * np.abs(tau_ref).max()
    assert np.abs(out.joint_accel(j) + 2.0 * np.sin(2 * t))[late].max() < 1e-5 * 2.0
    # the joint reaction force on the body is its centripetal + tangential inertia force
    th, w, al = 0.5 * np.sin(2 * t), np.cos(2 * t), -2.0 * np.sin(2 * t)
    dvec = np.column_stack([np.cos(th), 0 * th, -np.sin(th)])
    tvec = np.column_stack([-np.sin(th), 0 * th, -np.cos(th)])
    F_ref = m * d * (-(w ** 2)[:, None] * dvec + al[:, None] * tvec)
    assert np.abs(out.joint_force(j) - F_ref)[late].max() < 1e-5 * np.abs(F_ref).max()


def test_spring_latch_locks_at_target_and_conserves_momentum():
    s = ps.System(gravity=None)
    a = s.add_rigid_body(5.0, np.diag([0.3, 0.4, 0.5]), (0.0, 0.0, 0.0))
    b = s.add_rigid_body(1.0, np.diag([0.01, 0.05, 0.05]), (0.5, 0.0, 0.0))
    j = s.add_revolute(a, b, (0.2, 0.0, 0.0), (0.0, 0.0, 1.0))
    s.add_torsional_spring_damper(j, stiffness=2.0, damping=0.0, target_angle=0.5, latch=True)
    out = s.simulate(3.0, 1e-3, rho_inf=0.8, output_every=10, newton=TIGHT)
    th = out.joint_angle(j)
    k = np.argmax(th > 0.5 - 1e-9)
    assert 0 < k < len(th) - 10 and out.stats["n_restarts"] == 1
    assert np.abs(th[k + 1:] - 0.5).max() < 1e-9
    assert np.abs(out.joint_rate(j)[k + 1:]).max() < 1e-8
    P, L = out.momentum_linear, out.momentum_angular
    # the latch impulse is internal: momentum is unchanged across it (the O(dt^2) error of
    # generalized-alpha before it comes from the spring-driven motion at up to 2.4 rad/s)
    assert np.abs(P).max() < 1e-12
    assert np.abs(L[k:] - L[k]).max() < 1e-12
    assert np.abs(L - L[0]).max() < 1e-6 * 0.3           # |L_b| ~ 0.3 kg m^2/s at the latch
    # energy released by the spring is lost in the plastic impact: T after = 0 relative motion
    assert out.kinetic_energy[-1] < 1e-3 * out.kinetic_energy[k - 1]


def test_point_force_and_torque_on_a_free_body():
    s = ps.System(gravity=None)
    J = np.diag([0.2, 0.3, 0.4])
    b = s.add_rigid_body(2.0, J, (1.0, 0.0, 0.0))
    F = np.array([0.4, -0.2, 0.6])
    s.add_force(b, (1.0, 0.0, 0.0), lambda t: F)
    s.add_torque(b, lambda t: np.array([0.0, 0.0, 0.08]))
    out = s.simulate(1.0, 1e-3, rho_inf=0.9, output_every=100, newton=TIGHT)
    t = out.time[:, None]
    assert np.abs(out.position(b) - ([1.0, 0, 0] + 0.5 * F / 2.0 * t ** 2)).max() < 1e-12
    w = out.angular_velocity(b)
    assert np.abs(w[:, 2] - 0.2 * out.time).max() < 1e-7 and np.abs(w[:, :2]).max() < 1e-12
    R = out.orientation(b)
    ang = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    assert np.abs(ang - 0.1 * out.time ** 2).max() < 1e-6
