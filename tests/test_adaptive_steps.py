"""Error-controlled step size of the generalized-alpha integrator (StepControl) against
minimal-coordinate ODE references (scipy DOP853 at 1e-12), and its bookkeeping: outputs on the
nominal grid, latches, the step following the dynamics."""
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
    assert h.max() <= 0.02 + 1e-15 and h.size < 2000                # fewer steps than fixed 1 ms


def test_tighter_tolerance_gives_smaller_error():
    errs, steps = [], []
    for tol in (1e-5, 1e-6, 1e-7, 1e-8):
        s, hinge, ref, phi0 = _pendulum()
        out = s.simulate(2.0, 1e-3, output_every=50, newton=TIGHT, step_control=StepControl(tol))
        errs.append(np.abs(phi0 - out.joint_angle(hinge) - ref.sol(out.time)[0]).max())
        steps.append(out.steps["h"].size)
    assert all(np.diff(np.log(errs)) < 0), errs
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
    assert h[t > 0.5].min() == pytest.approx(0.01)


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
