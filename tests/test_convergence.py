"""The default mesh is converged: mesh studies of what the telescope reports.

Nested refinement (petalsim.fdst.convergence): the default mesh, twice and four times finer in
every direction, Richardson estimates from the three. Tolerances are the requirements the
default mesh was chosen by (docs in README, "Mesh convergence").
"""
import math

import pytest

from petalsim.fdst import convergence as cv


def test_richardson_recovers_a_known_order():
    u = [1.0 + 0.3 * h ** 2 for h in (1.0, 0.5, 0.25)]
    p, est = cv.richardson(*u)
    assert p == pytest.approx(2.0, rel=1e-12) and est == pytest.approx(1.0, rel=1e-12)
    p, est = cv.richardson(1.0, 0.9, 0.95)           # not monotone: no extrapolation
    assert math.isnan(p) and est == 0.95


@pytest.mark.slow
def test_clamped_petal_at_the_default_mesh():
    """f1 within 2% and the 1 N rim-midpoint deflection within 3% of the converged value."""
    rows = {r.quantity: r for r in cv.clamped_petal()}
    assert rows["f1"].default_error < 0.02
    assert rows["Q0 deflection, 1 N"].default_error < 0.03
    for q in ("f1", "f2", "f3", "f4", "Q0 deflection, 1 N"):
        assert rows[q].change_to_twice_finer < 0.02, q


@pytest.mark.slow
def test_center_mirror_on_its_hub_converges():
    """1 N at JQ0: the deflection changes by less than 2% from the default mesh to twice finer
    (a single-node mount diverged: 0.30 / 0.49 / 0.65 / 0.79 / 0.92 mm for n = 2..32)."""
    rows = {r.quantity: r for r in cv.center_on_hub()}
    w = rows["JQ0 deflection, 1 N"]
    assert w.change_to_twice_finer < 0.02
    assert abs(w.values[2] - w.values[1]) < abs(w.values[1] - w.values[0])   # converging
    assert w.default_error < 0.03


@pytest.mark.slow
def test_deployed_telescope_frequencies_converge():
    """The deployed telescope on its fixed hub (every hinge locked): its lowest four
    frequencies change by less than 3% from the default mesh to twice finer, and decrease (a
    conforming displacement model converges from above)."""
    for r in cv.deployed_modes(levels=(1, 2), supports=("center-fixed",)):
        assert r.change_to_twice_finer < 0.03, r.quantity
        assert r.values[1] < r.values[0], r.quantity
