"""The Newton iteration's factor reuse and the step control's rarely taken paths: counted work as
the suite's default (tests/conftest.py), the timed path with clocks of the test's own (never the
machine's), the backoff after failed reuse (1, 3, 7, ... steps fresh), ``StepControl.h_max``,
steps rejected by their error estimate, and the give-up after too many step cuts."""
import numpy as np
import pytest

import petalsim as ps
from petalsim.solvers import NewtonOptions, StepControl, Status
from petalsim.solvers import newton as newton_module
from petalsim.solvers.generalized_alpha import GeneralizedAlpha, Integrator
from petalsim.solvers.reuse import COST_VARIABLE, MAX_FRESH_STEPS, ReuseCosts
from test_adaptive_steps import _pendulum as _pendulum_and_reference
from test_linear_solvers import _hub_and_plate


def _pendulum():
    """The rigid pendulum of test_adaptive_steps and its reference angle ``t -> angle``."""
    s, hinge, ref, phi0 = _pendulum_and_reference()
    return s, hinge, lambda t: phi0 - ref.sol(t)[0]


class WorkClock:
    """A fake wall clock that advances by ``iteration_s`` per Newton iteration and
    ``factorization_s`` per factorization the integrator has made."""

    def __init__(self, iteration_s, factorization_s):
        self.iteration_s, self.factorization_s, self.stats = iteration_s, factorization_s, None

    def __call__(self):
        return self.stats["n_newton"] * self.iteration_s + self.stats["n_factorizations"] * self.factorization_s


def _hub_and_plate_run(newton, clock=None, t_end=0.1, torque=0.4):
    s, plate, _ = _hub_and_plate(torque=torque)
    p = s.compile()
    kwargs = {} if clock is None else {"clock": clock}
    integ = Integrator(p, GeneralizedAlpha(0.9), newton, **kwargs)
    if clock is not None:
        clock.stats = integ.stats
    rec = integ.run(p.q0, p.v0, t_end, 1e-3, 10)
    assert rec.status.success, rec.message
    return integ, rec


def test_the_integrator_takes_a_declared_problem():
    with pytest.raises(ps.InputError, match="problem: must be a petalsim.solvers.Problem"):
        Integrator(object(), GeneralizedAlpha(0.9), NewtonOptions())


def test_the_suite_runs_with_counted_reuse_by_default():
    """tests/conftest.py sets the counted default: an integrator given no factorization cost
    counts work (30 iterations a factorization) and never reads its clock."""
    def no_clock():
        raise AssertionError("the counted path read the wall clock")
    integ, rec = _hub_and_plate_run(NewtonOptions(linear_solver="superlu"), clock=no_clock)
    assert integ.reuse.counted and integ.reuse.factorization_cost == 30.0
    assert rec.stats["n_factorizations"] >= 2


@pytest.mark.parametrize("text", ["0", "-3", "inf", "nan", "thirty"])
def test_the_factorization_cost_variable_is_validated(monkeypatch, text):
    monkeypatch.setenv(COST_VARIABLE, text)
    s, _, _ = _pendulum()
    with pytest.raises(ps.InputError, match=f"{COST_VARIABLE}: must be a positive number of iterations"):
        Integrator(s.compile(), GeneralizedAlpha(0.9), NewtonOptions())


def test_a_timed_run_with_a_clock_that_counts_work_is_the_counted_run(monkeypatch):
    """The timed path measures with the clock it is given: a clock reading 2^-10 s an iteration
    and 30 times that a factorization (powers of two: the cost ratios exact) makes every reuse
    decision of the counted run at cost 30, so the two runs are the same bit for bit."""
    counted, a = _hub_and_plate_run(NewtonOptions(linear_solver="superlu", factorization_cost=30.0))
    monkeypatch.delenv(COST_VARIABLE)
    timed, b = _hub_and_plate_run(NewtonOptions(linear_solver="superlu"), WorkClock(2.0 ** -10, 30 * 2.0 ** -10))
    assert not timed.reuse.counted and counted.reuse.counted
    assert timed.reuse.t_fact == 30 * 2.0 ** -10
    assert a.stats == b.stats and np.array_equal(a.q, b.q)


def test_the_timed_reuse_follows_the_measured_cost_of_a_factorization(monkeypatch):
    """The plate spun up ten times harder, its old factors not co-rotated: factorizations that
    take 1000 iterations' time are renewed about half as often as ones that take one
    iteration's time (22 against 40 in 150 steps), for more iterations (531 against 374); old
    factors then get up to 4 max_iter iterations."""
    monkeypatch.delenv(COST_VARIABLE)
    stats = {}
    for cost in (1.0, 1000.0):
        integ, rec = _hub_and_plate_run(NewtonOptions(linear_solver="superlu", corotate=False),
                                        WorkClock(1e-4, cost * 1e-4), t_end=0.15, torque=4.0)
        assert integ.reuse.t_fact == pytest.approx(cost * 1e-4, rel=1e-12)
        assert integ.reuse.iteration_budget(12) == (12 if cost == 1.0 else 48)
        stats[cost] = rec.stats
    cheap, dear = stats[1.0], stats[1000.0]
    assert dear["n_factorizations"] < 0.7 * cheap["n_factorizations"], (cheap, dear)
    assert dear["n_newton"] > 1.2 * cheap["n_newton"]
    assert dear["n_refactor_cost"] == 0 < cheap["n_refactor_cost"]


def test_reuse_backoff_doubles_and_resets():
    """After an attempt with old factors that cost more than a factorization fails, the next
    1, 3, 7, ... 63 steps start fresh; one that cost less changes nothing; a step converged on old
    factors resets the backoff."""
    costs = ReuseCosts({"n_newton": 0, "n_factorizations": 0}, 30.0)
    costs.t_fact = 30.0
    runs = []
    for _ in range(8):
        costs.reuse_failed(wasted=31.0)
        fresh = 0
        while costs.take_fresh_step():
            fresh += 1
        runs.append(fresh)
    assert runs == [1, 3, 7, 15, 31, 63, MAX_FRESH_STEPS, MAX_FRESH_STEPS]
    costs.reuse_succeeded()
    costs.reuse_failed(wasted=29.0)             # cheaper than a factorization: keep reusing
    assert not costs.take_fresh_step()
    costs.reuse_failed(wasted=31.0)
    assert costs.fresh_steps == 3               # (the cheap failure counted in the backoff)


def _refusing_old_factors(monkeypatch, integ, refuse):
    """Make every attempt with old factors at a step ``refuse(k)`` selects fail; returns the
    ``(step, fresh)`` of every attempt."""
    calls = []
    real = newton_module.Newton.attempt

    def attempt(self, st, h, fresh):
        k = integ.stats["n_steps"] + 1
        calls.append((k, fresh))
        if not fresh and refuse(k):
            raise newton_module.StepFailure("old factors refused")
        return real(self, st, h, fresh)
    monkeypatch.setattr(newton_module.Newton, "attempt", attempt)
    return calls


def _still_clock_pendulum(monkeypatch):
    """The pendulum with a clock that stands still: every failed attempt costs as much as a
    factorization (nothing), so each one sets the backoff."""
    monkeypatch.delenv(COST_VARIABLE)
    s, _, _ = _pendulum()
    p = s.compile()
    return p, Integrator(p, GeneralizedAlpha(0.9), NewtonOptions(linear_solver="superlu"), clock=lambda: 0.0)


def test_failed_reuse_makes_the_next_steps_start_fresh(monkeypatch):
    """Every attempt with old factors fails: reuse is tried again at steps 1, 3, 7, 15, 31 and
    63, every other step starts with fresh factors, and each failure is retried fresh within its
    step."""
    p, integ = _still_clock_pendulum(monkeypatch)
    calls = _refusing_old_factors(monkeypatch, integ, lambda k: True)
    rec = integ.run(p.q0, p.v0, 0.07, 1e-3)
    assert rec.status.success and rec.stats["n_steps"] == 70
    assert [k for k, fresh in calls if not fresh] == [1, 3, 7, 15, 31, 63]
    assert rec.stats["n_retries"] == 6 and rec.stats["n_rejected"] == 0
    assert len(calls) == 70 + 6


def test_a_step_converged_on_old_factors_resets_the_backoff(monkeypatch):
    """Old factors refused at steps 1, 3 and 20 only: steps 2 and 4-6 start fresh (backoff 1,
    then 3), step 7 converges on old factors, so after the failure at step 20 only step 21
    starts fresh (backoff 1 again, not 7)."""
    p, integ = _still_clock_pendulum(monkeypatch)
    calls = _refusing_old_factors(monkeypatch, integ, lambda k: k in (1, 3, 20))
    rec = integ.run(p.q0, p.v0, 0.03, 1e-3)
    assert rec.status.success and rec.stats["n_steps"] == 30
    first = {}
    for k, fresh in calls:
        first.setdefault(k, fresh)
    assert sorted(k for k, fresh in first.items() if fresh) == [2, 4, 5, 6, 21]
    assert rec.stats["n_retries"] == 3


def test_h_max_bounds_the_error_controlled_steps():
    """Without ``h_max`` the pendulum's steps grow past 8 ms at a step tolerance of 1e-4; with
    ``h_max`` = 3 ms none is longer, more are taken, and the angle still meets the reference."""
    steps = {}
    for h_max in (None, 3e-3):
        s, hinge, ref = _pendulum()
        out = s.simulate(1.0, 1e-3, output_every=20, newton=NewtonOptions(tol=1e-12),
                         step_control=StepControl(1e-4, h_max=h_max))
        assert out.success
        np.testing.assert_allclose(out.time, np.arange(51) * 0.02, atol=1e-12)
        assert np.abs(out.joint_angle(hinge) - ref(out.time)).max() < 2e-2
        steps[h_max] = out.steps["h"]
    assert steps[None].max() > 8e-3
    assert steps[3e-3].max() <= 3e-3 * (1 + 1e-12)
    assert steps[3e-3].size > steps[None].size


def test_steps_above_the_error_tolerance_are_retaken_smaller():
    """A first step of dt = 50 ms on the pendulum at a step tolerance of 1e-7: its error
    estimate is far above the tolerance, so it is rejected and retaken at most 0.2 of the size
    it was (its estimate asks for less), and the run meets the reference to 1e-3 rad."""
    s, hinge, ref = _pendulum()
    out = s.simulate(1.0, 5e-2, output_every=2, newton=NewtonOptions(tol=1e-12),
                     step_control=StepControl(1e-7))
    assert out.success
    assert out.stats["n_rejected_error"] >= 1
    assert out.steps["h"][0] <= 0.2 * 5e-2 * (1 + 1e-12)
    assert np.abs(out.joint_angle(hinge) - ref(out.time)).max() < 1e-3


@pytest.mark.parametrize("adaptive", [False, True])
def test_newton_failures_give_up_after_the_step_cuts(adaptive):
    """One Newton iteration per attempt never converges on the pendulum: the step is cut twice
    (``max_step_cuts`` = 2), then the run stops with NEWTON_FAILED at t = 0, the record holding
    the initial state; with ``throw`` a ConvergenceError carries that record."""
    s, _, _ = _pendulum()
    newton = NewtonOptions(max_iter=1, max_step_cuts=2, tol=1e-12)
    control = StepControl(1e-6) if adaptive else None
    out = s.simulate(0.5, 0.1, newton=newton, step_control=control)
    assert out.status is Status.NEWTON_FAILED and not out.success
    assert "stopped at t = 0 s after 3 step cuts" in out.message
    assert out.stats["n_rejected"] == 3 and out.stats["n_steps"] == 0
    np.testing.assert_array_equal(out.time, [0.0])
    with pytest.raises(ps.ConvergenceError, match="Newton did not converge") as info:
        s.simulate(0.5, 0.1, newton=newton, step_control=control, throw=True)
    assert info.value.partial is not None and info.value.partial.status is Status.NEWTON_FAILED
