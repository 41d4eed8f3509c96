"""Every test runs with counted Newton reuse: the integrator's factor-reuse decisions count work
(a factorization = :data:`COUNTED_FACTORIZATION_COST` iterations) instead of measuring wall
time, so a test's steps, iterations and results do not depend on the machine's load
(:mod:`petalsim.solvers.reuse`). The variable is in the environment, so child processes (CLI
runs, sweep workers) inherit it. A test of the timed path removes it
(``monkeypatch.delenv(COST_VARIABLE)``) and gives the integrator a clock of its own."""
import pytest

from petalsim.solvers.reuse import COST_VARIABLE

#: the cost ``simulation.reproducible`` runs use (petalsim.fdst.run.REPRODUCIBLE_COST)
COUNTED_FACTORIZATION_COST = "30"


@pytest.fixture(autouse=True)
def counted_newton_reuse(monkeypatch):
    monkeypatch.setenv(COST_VARIABLE, COUNTED_FACTORIZATION_COST)
