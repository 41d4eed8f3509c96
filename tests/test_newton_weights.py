"""Newton's increment weights: an ANCF shell's nodal slopes are held to the accuracy of its
positions (scale ``L / l``, ``l`` the chart size of the largest element at the node), not to a
unit scale (petalsim.mbs.scales.newton_scale)."""
import numpy as np

import petalsim as ps
from petalsim.solvers.generalized_alpha import GeneralizedAlpha, Integrator, NewtonOptions

E, NU, RHO, H = 70e9, 0.0, 2700.0, 2e-3


def _plate(nx=4, ny=2):
    mesh = ps.mesh.rectangle(1.0, 0.5, nx=nx, ny=ny)
    el = ps.KirchhoffShell(mesh, ps.Laminate.isotropic(E, NU, RHO, H))
    s = ps.System(gravity=(0.0, 0.0, -9.81))
    plate = s.add_shell(el, name="plate")
    s.fix(plate, nodes=np.flatnonzero(np.abs(mesh.nodes[:, 0]) < 1e-9), dofs="all", name="clamp")
    return s, plate, mesh


def test_slope_weights_are_the_model_length_over_the_element_size():
    s, plate, mesh = _plate()
    p = s.compile()
    L = np.linalg.norm([0.5, 0.25])             # largest distance of a node from the centroid
    assert p.L == np.float64(L) or abs(p.L - L) < 1e-12
    w = p.newton_scale.reshape(-1, 9)
    np.testing.assert_allclose(w[:, :3], L, rtol=1e-12)           # positions: the model length
    np.testing.assert_allclose(w[:, 3:], L / 0.25, rtol=1e-12)    # slopes: over a 0.25 m element
    np.testing.assert_array_equal(p.coordinate_scale.reshape(-1, 9)[:, 3:], 1.0)   # error weights


def _tip_history(unit_weights, tol, factorization_cost=30.0):
    s, plate, mesh = _plate()
    p = s.compile()
    if unit_weights:
        p.newton_scale = p.coordinate_scale.copy()
    integ = Integrator(p, GeneralizedAlpha(0.9), NewtonOptions(tol=tol, factorization_cost=factorization_cost))
    tip = s._bodies[plate.index].offset + 9 * int(np.argmax(mesh.nodes[:, 0])) + 2
    rec = integ.run(p.q0, p.v0, 0.05, 1e-3, 1)
    assert rec.status.name == "SUCCESS"
    return rec.q[:, tip] - p.q0[tip]


def test_slope_weights_keep_the_response_as_converged():
    """A plate dropped under gravity for 50 ms at the default Newton tolerance: the tip
    deflection's Newton error (against a run at 1e-14) with the slope weights is within 2x the one
    with unit weights (measured 3.7e-8 against 2.4e-8 m, 2.4e-6 of the 15 mm deflection) and
    below 1e-5 of the deflection."""
    ref = _tip_history(True, 1e-14, None)
    assert np.abs(ref).max() > 1e-2                              # it fell 15 mm
    err_slope = np.abs(_tip_history(False, 1e-10) - ref).max()
    err_unit = np.abs(_tip_history(True, 1e-10) - ref).max()
    assert err_slope < 2.0 * err_unit, (err_slope, err_unit)
    assert err_slope < 1e-5 * np.abs(ref).max()
