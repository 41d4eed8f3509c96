"""Runs are reproducible bit for bit when the Newton reuse decisions count work instead of
measuring wall time (``NewtonOptions.factorization_cost``), whatever the thread count and after a
TOML round trip of the scenario (with SuperLU: PARDISO is reproducible at a given thread count,
and agrees across thread counts to 1e-10, tests/test_linear_solvers.py)."""
import numpy as np
import pytest

import petalsim as ps
from petalsim import threads
from petalsim.fdst.stream import run_scenario
from petalsim.solvers import NewtonOptions

COARSE = {"mesh": {"center_n": 4, "center_n_radial": 1, "petal_n_radial": 2, "petal_n_circ": 4},
          "simulation": {"t_end": 0.03}, "output": {"every": 1, "vtu_every": 0, "plots": False}}


def history(sc, n_threads, solver="superlu", tol=None):
    """Opening angle, Q0 and JQ0 at every output of ``sc`` on ``n_threads`` threads (``None``:
    the default), the Newton decisions counting work (``tol``: the Newton tolerance, if not the
    default)."""
    rows = []
    threads.set_threads(n_threads)
    extra = {} if tol is None else {"tol": tol}
    try:
        res = run_scenario(sc, newton=NewtonOptions(factorization_cost=30.0, linear_solver=solver, **extra),
                           on_output=lambda f: rows.append(np.concatenate(
                               [np.ravel(f.values[k]) for k in ("opening_angle", "q0_deformation",
                                                                 "jq0_deformation")])))
    finally:
        threads.set_threads(None)
    assert res.status == "completed"
    return np.array(rows)


def test_counted_work_makes_runs_bit_identical():
    sc = ps.get_preset("elastic-hinge").updated(COARSE)
    a = history(sc, 1)
    b = history(ps.Scenario.from_toml(sc.to_toml()), 2)
    assert a.shape == b.shape and np.abs(a[:, 0]).max() > 1e-3       # the petal moved
    assert np.array_equal(a, b)


def test_factorization_cost_is_validated():
    with pytest.raises(ps.InputError, match="newton.factorization_cost: must be None or a positive"):
        NewtonOptions(factorization_cost=0.0)
