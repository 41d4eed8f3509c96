"""The release latch of an elastic hinge: a petal whose drive starts at ``start_time`` = 0.5 s
stays folded until then and afterwards moves exactly as the same petal released at t = 0,
shifted by 0.5 s.

Scenario: the ``elastic-hinge`` preset (A1 elastic, A2..A8 held) on a coarse mesh (4 x 1
elements per sub-mirror, 3 x 3 Gauss points), dt 1 ms, an output every 10 steps (10 ms, so that
0.5 s is an output time and both runs share their output times after it), 0.1 s of motion. (At
dt 2 ms the release's first steps are near the limit of Newton's convergence with
``rho_inf`` 0.8: a step was cut now and then, depending on the wall-clock-timed reuse of the
factors, so the two runs' step counts could differ.)
Center-fixed, and free-floating too: with every petal held and no external force nothing moves
before the release in either configuration (the satellite included), so the delayed run starts
its motion from the same state as the t = 0 run. Found: the shifted motions agree to 3e-10 rad in
the opening angle, 1e-7 rad/s in its rate and 1e-7 of the peak Q0 deformation (the release ramp
is evaluated at ``t - start_time``, whose round-off differs between the runs), with the same
number of steps after the release (no step-size adaptivity kicks in); the tolerances are ten
times those.
"""
from __future__ import annotations

import numpy as np
import pytest

import petalsim as ps

START = 0.5                 # release of the delayed run [s]
MOTION = 0.1                # simulated after the release [s]
DT, EVERY = 1e-3, 10
MESH = {"center_n": 4, "center_n_radial": 1, "center_grading": 1.0, "petal_n_radial": 1,
        "petal_n_circ": 4, "petal_grading": 1.0, "quadrature": 3}


def _run(support, start_time, t_end):
    sc = ps.get_preset("elastic-hinge").updated({
        "support": support, "mesh": MESH, "petals": {"A1": {"start_time": start_time}},
        "simulation": {"t_end": t_end, "dt": DT, "reproducible": True},   # (not load-dependent)
        "output": {"every": EVERY, "vtu_every": 0, "plots": False}})
    assert sc.petals.A1.drive == "elastic" and sc.deploying == ("A1",)
    ds = ps.run(sc)
    assert ds.attrs["status"] == "completed", ds.attrs["stop_reason"]
    return ds


@pytest.fixture(scope="module", params=["center-fixed", "free-floating"])
def runs(request):
    return request.param, _run(request.param, 0.0, MOTION), _run(request.param, START, START + MOTION)


def test_the_delayed_petal_stays_folded_until_its_start_time(runs):
    support, _, late = runs
    t = late.time.values
    before = t < START - 1e-12
    assert before.sum() == round(START / (DT * EVERY))              # outputs 0 .. 0.49 s
    np.testing.assert_allclose(late.opening_angle.values[before], 0.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(late.opening_rate.values[before], 0.0, rtol=0, atol=1e-9)
    # no deformation, no motion: zero up to the Newton tolerance (a few 1e-12 m seen)
    np.testing.assert_allclose(late.q0_deformation.values[before], 0.0, rtol=0, atol=1e-9)
    if support == "free-floating":                                   # the spacecraft at rest too
        np.testing.assert_allclose(late.satellite_displacement.values[before], 0.0, rtol=0, atol=1e-9)
        np.testing.assert_allclose(late.pointing_deviation.values[before], 0.0, rtol=0, atol=1e-9)
    # at the start time itself the latch lets go: still folded at that instant
    at = np.flatnonzero(np.isclose(t, START, rtol=0, atol=1e-12))
    assert at.size == 1 and abs(late.opening_angle.values[at[0], 0]) <= 1e-9


def test_after_the_release_the_motion_is_the_t0_motion_shifted(runs):
    _, early, late = runs
    after = late.time.values >= START - 1e-12
    # the same output times, shifted by exactly 0.5 s (and the same steps after the release)
    np.testing.assert_allclose(late.time.values[after] - START, early.time.values, rtol=0, atol=1e-12)
    assert int(late.attrs["n_steps"]) - int(early.attrs["n_steps"]) == round(START / DT)
    opening = early.opening_angle.values
    assert opening[-1, 0] > 0.1                                      # A1 really opens (~0.14 rad)
    np.testing.assert_allclose(late.opening_angle.values[after], opening, rtol=0, atol=3e-9)
    np.testing.assert_allclose(late.opening_rate.values[after], early.opening_rate.values, rtol=0, atol=1e-6)
    np.testing.assert_allclose(late.opening_angle.values[:, 1:], 0.0, rtol=0, atol=1e-9)   # held
    q0 = early.q0_deformation.values
    np.testing.assert_allclose(late.q0_deformation.values[after], q0, rtol=0, atol=1e-6 * np.abs(q0).max())
