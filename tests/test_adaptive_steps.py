"""Error-controlled step size of the generalized-alpha integrator (StepControl) against
minimal-coordinate ODE references (scipy DOP853 at 1e-12), and its bookkeeping: outputs on the
nominal grid interpolated inside steps longer than the output interval, steps ending at the
drives' breakpoints, latches, the step following the dynamics."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import petalsim as ps
from petalsim.solvers import StepControl

TIGHT = ps.NewtonOptions(tol=1e-12)


def _pendulum(phi0=2.8, l=0.5, m=2.0, Iyy=0.1):
    s = ps.System(gravity=(0.0, 0.0, -9.81))
    d = np.array([np.sin(phi0), 0.0, -np.cos(phi0)])
    c, sn = np.cos(np.pi / 2 - phi0), np.sin(np.pi / 2 - phi0)
    link = s.add_rigid_body(m, np.diag([0.01, Iyy, Iyy]), l * d, orientation=[[c, 0, sn], [0, 1, 0], [-sn, 0, c]])
    hinge = s.add_revolute(s.ground, link, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    Ip = Iyy + m * l * l
    ref = solve_ivp(lambda t, y: [y[1], -m * 9.81 * l * np.sin(y[0]) / Ip], (0.0, 2.0), [phi0, 0.0],
                    method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    return s, hinge, ref, phi0


@pytest.mark.parametrize("tol", [1e-5, 1e-7])
def test_adaptive_pendulum_meets_the_reference_and_lands_on_the_output_grid(tol):
    s, hinge, ref, phi0 = _pendulum()
    out = s.simulate(2.0, 1e-3, output_every=20, newton=TIGHT, step_control=StepControl(tol))
    assert out.success
    np.testing.assert_allclose(out.time, np.arange(101) * 0.02, atol=1e-12)
    err = np.abs(phi0 - out.joint_angle(hinge) - ref.sol(out.time)[0]).max()
    assert err < {1e-5: 2e-2, 1e-7: 2e-3}[tol], err
    h = out.steps["h"]
    assert h.size < 2000                # fewer steps than fixed 1 ms


def test_tighter_tolerance_gives_smaller_error():
    errs, steps = [], []
    for tol in (1e-5, 1e-6, 1e-7, 1e-8):
        s, hinge, ref, phi0 = _pendulum()
        out = s.simulate(2.0, 1e-3, output_every=50, newton=TIGHT, step_control=StepControl(tol))
        errs.append(np.abs(phi0 - out.joint_angle(hinge) - ref.sol(out.time)[0]).max())
        steps.append(out.steps["h"].size)
    # global error ~ tol^(2/3) but not monotone step by step (the pendulum's phase error changes
    # sign with the step sequence): the loosest is the worst, the tightest the best
    assert errs[0] > max(errs[1:]) and errs[3] < min(errs[:3]), errs
    assert all(np.diff(steps) > 0), steps
    # third-order local error estimate: 10x tighter costs about 10^(1/3) = 2.15x the steps
    assert steps[-1] / steps[-2] == pytest.approx(10 ** (1 / 3), rel=0.35)


def test_step_follows_a_fast_start_then_grows():
    """A body swung by a stiff spring through a heavy damper (time constant J / c = 5 ms, then a
    slow creep): small steps at the start, the output interval later; the angle agrees with the
    ODE."""
    s = ps.System(gravity=None)
    J, k, c = 0.01, 2.0, 2.0
    b = s.add_rigid_body(1.0, np.diag([J, J, J]), (0.0, 0.0, 0.0))
    j = s.add_revolute(s.ground, b, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    s.add_torsional_spring_damper(j, stiffness=k, damping=c, target_angle=1.0)
    out = s.simulate(1.0, 1e-4, output_every=100, newton=TIGHT, step_control=StepControl(1e-7))
    ref = solve_ivp(lambda t, y: [y[1], (k * (1.0 - y[0]) - c * y[1]) / J], (0, 1), [0, 0],
                    method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    assert np.abs(out.joint_angle(j) - ref.sol(out.time)[0]).max() < 1e-4
    t, h = out.steps["time"], out.steps["h"]
    assert h[t < 0.01].max() < 0.2 * h[t > 0.5].min()
    assert np.median(h[t > 0.5]) > 0.01     # longer than the output interval: dense output


def test_adaptive_latch_locks_at_target():
    s = ps.System(gravity=None)
    a = s.add_rigid_body(5.0, np.diag([0.3, 0.4, 0.5]), (0.0, 0.0, 0.0))
    b = s.add_rigid_body(1.0, np.diag([0.01, 0.05, 0.05]), (0.5, 0.0, 0.0))
    j = s.add_revolute(a, b, (0.2, 0.0, 0.0), (0.0, 0.0, 1.0))
    s.add_torsional_spring_damper(j, stiffness=2.0, damping=0.0, target_angle=0.5, latch=True)
    out = s.simulate(3.0, 1e-3, rho_inf=0.8, output_every=10, newton=TIGHT, step_control=StepControl(1e-7))
    th = out.joint_angle(j)
    k = np.argmax(th > 0.5 - 1e-9)
    assert 0 < k < len(th) - 10 and out.stats["n_restarts"] == 1
    assert np.abs(th[k + 1:] - 0.5).max() < 1e-9
    assert np.abs(out.momentum_linear).max() < 1e-12


def test_step_control_rejects_bad_settings():
    with pytest.raises(ps.InputError, match="step_control.tol"):
        StepControl(0.0)
    with pytest.raises(ps.InputError, match="step_control.grow"):
        StepControl(1e-6, grow=1.0)
    for bad in (-1e-3, 0.5, float("nan"), True):
        with pytest.raises(ps.InputError, match=r"step_control.newton_fraction: must be in \[0, 0.1\]"):
            StepControl(1e-6, newton_fraction=bad)


def test_newton_stops_at_a_fraction_of_the_step_tolerance():
    """With the Newton tolerance at 1e-3 of the step tolerance (instead of 1e-12) the pendulum
    takes fewer Newton iterations and still meets the DOP853 reference as closely: the two runs
    differ by far less than either's error."""
    runs = {}
    for fraction in (0.0, 1e-3):
        s, hinge, ref, phi0 = _pendulum()
        out = s.simulate(2.0, 1e-3, output_every=20, step_control=StepControl(1e-7, newton_fraction=fraction),
                         newton=ps.NewtonOptions(tol=1e-12, factorization_cost=30.0))
        assert out.success
        runs[fraction] = (phi0 - out.joint_angle(hinge), out.stats["n_newton"], ref.sol(out.time)[0])
    (a, n_tight, ref_a), (b, n_loose, ref_b) = runs[0.0], runs[1e-3]
    err = np.abs(a - ref_a).max()
    assert np.abs(b - ref_b).max() < 1.1 * err
    assert a.shape == b.shape and np.abs(a - b).max() < 0.05 * err
    assert n_loose < 0.9 * n_tight, (n_loose, n_tight)


def test_interpolated_state_is_exact_for_cubics():
    """Cubic Hermite inside a step: q from (q, q') and q' from (q', q'') at both ends, so a cubic
    q(t) (quadratic q') is reproduced exactly; q'', a and the multipliers are linear."""
    from petalsim.solvers.dense_output import interpolate_state
    from petalsim.solvers.record import State
    rng = np.random.default_rng(3)
    c = rng.normal(size=(4, 5))
    def state(t):
        q = c[0] + c[1] * t + c[2] * t ** 2 + c[3] * t ** 3
        v = c[1] + 2 * c[2] * t + 3 * c[3] * t ** 2
        acc = 2 * c[2] + 6 * c[3] * t
        return State(t, q, v, acc, acc + 1.0, np.array([t, 2 * t]))
    a, b = state(0.2), state(0.45)
    for t in (0.2, 0.26, 0.3, 0.41, 0.45):
        s, ref = interpolate_state(a, b, t), state(t)
        np.testing.assert_allclose(s.q, ref.q, rtol=0, atol=1e-13)
        np.testing.assert_allclose(s.v, ref.v, rtol=0, atol=1e-13)
        np.testing.assert_allclose(s.acc, ref.acc, rtol=0, atol=1e-13)    # linear in t: exact
        np.testing.assert_allclose(s.lam, ref.lam, rtol=0, atol=1e-13)
        assert s.t == t


def test_outputs_inside_long_steps_meet_the_oscillator_solution():
    """Undamped oscillator (J = 0.01 kg m^2 on a 1 N m/rad spring, period 0.63 s), outputs every
    1 ms while the steps are ~16x longer: the interpolated angles and rates match cos/sin to the
    accuracy of the step ends."""
    s = ps.System(gravity=None)
    J, k = 0.01, 1.0
    b = s.add_rigid_body(1.0, np.diag([J, J, J]), (0.0, 0.0, 0.0))
    j = s.add_revolute(s.ground, b, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    s.add_torsional_spring_damper(j, stiffness=k, target_angle=0.1)
    out = s.simulate(1.0, 1e-3, output_every=1, newton=TIGHT, step_control=StepControl(1e-5))
    w = np.sqrt(k / J)
    np.testing.assert_allclose(out.time, np.arange(1001) * 1e-3, atol=1e-12)
    assert np.median(out.steps["h"]) > 10e-3
    err = np.abs(out.joint_angle(j) - 0.1 * (1.0 - np.cos(w * out.time))).max()
    ends = np.isin(np.round(out.time, 9), np.round(out.steps["time"], 9))
    err_ends = np.abs(out.joint_angle(j)[ends] - 0.1 * (1.0 - np.cos(w * out.time[ends]))).max()
    assert err < 3e-3 and err < 2.0 * err_ends, (err, err_ends)    # amplitude 0.1 rad
    # an interpolated output reports the solver's constraint violation (its step's), not the
    # interpolant's
    assert np.max(out.constraint_violation) <= np.max(out.steps["constraint_violation"])


def test_steps_end_at_breakpoints():
    """A servo at constant rate from t = 0.3 s (its rate jumps): a step ends at 0.3 s exactly,
    and the released spring's start time likewise."""
    s = ps.System(gravity=None)
    b = s.add_rigid_body(1.0, np.diag([0.01, 0.01, 0.01]), (0.0, 0.0, 0.0))
    j = s.add_revolute(s.ground, b, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    s.add_servo(j, lambda t: 0.5 * max(0.0, t - 0.3), breakpoints=[0.3])
    out = s.simulate(1.0, 1e-3, output_every=10, newton=TIGHT, step_control=StepControl(1e-6))
    assert np.min(np.abs(out.steps["time"] - 0.3)) < 1e-12
    # interpolated between steps from the step ends' velocities (index 3: O(h^2) there)
    np.testing.assert_allclose(out.joint_angle(j), 0.5 * np.maximum(0.0, out.time - 0.3), atol=1e-6)
    s = ps.System(gravity=None)
    b = s.add_rigid_body(1.0, np.diag([0.01, 0.01, 0.01]), (0.0, 0.0, 0.0))
    j = s.add_revolute(s.ground, b, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    s.add_torsional_spring_damper(j, stiffness=1.0, target_angle=0.2, start_time=0.25, release_time=0.05)
    assert s.compile().breakpoints().tolist() == [0.25, 0.3]
    out = s.simulate(0.5, 1e-3, output_every=10, newton=TIGHT, step_control=StepControl(1e-6))
    assert np.min(np.abs(out.steps["time"] - 0.25)) < 1e-12 and out.stats["n_restarts"] == 1
    assert np.abs(out.joint_angle(j)[out.time <= 0.25]).max() < 1e-12


def test_servo_breakpoints_are_validated():
    s = ps.System(gravity=None)
    b = s.add_rigid_body(1.0, np.diag([0.01, 0.01, 0.01]), (0.0, 0.0, 0.0))
    j = s.add_revolute(s.ground, b, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    with pytest.raises(ps.InputError, match="breakpoints"):
        s.add_servo(j, lambda t: 0.0, breakpoints=[-1.0])
