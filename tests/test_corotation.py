"""Co-rotated factors (``NewtonOptions.corotate``): the Newton iteration solves with old factors in
the bases of the shells rotated since the factorization.

Its basis is exact: an ANCF shell's internal force is objective and its coordinates are global
vectors, so a rigid motion ``q -> T q + d`` (``T = I (x) R``) gives ``f(T q + d) = T f(q)`` and
``K(T q + d) = T K(q) T^T``; the mass matrix is constant. The option changes the iteration only:
runs with and without it agree to the Newton tolerance, with fewer factorizations when shells
rotate, and a free-floating model's linear momentum stays conserved to round-off.
"""
import numpy as np
import pytest

import petalsim as ps
from petalsim.fdst.model import build_geometry, build_laminate
from petalsim.solvers import NewtonOptions, StepControl
from test_linear_solvers import _hub_and_plate


def _swinging_plate():
    """The plate hinged to a heavy free hub and swung through ~40 degrees by a joint torque
    pulse (the hub barely counter-rotates)."""
    return _hub_and_plate(hub_mass=500.0, hub_inertia=(50.0, 40.0, 30.0), torque=12.0, duration=0.3)


def _rotation(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def _petal_shell():
    sc = ps.get_preset("default").updated({"mesh": {"petal_n_radial": 3, "petal_n_circ": 4}})
    return ps.KirchhoffShell(build_geometry(sc).petal_mesh(0), build_laminate(sc))


def _rigidly_moved(el, q, R, d):
    c = q.reshape(-1, 3) @ R.T
    c[0::3] += d                                   # positions move, slopes only rotate
    return c.ravel()


def test_a_rigid_motion_rotates_the_shells_force_and_tangent():
    el = _petal_shell()
    rng = np.random.default_rng(2)
    q = el.q_ref + 1e-4 * rng.standard_normal(el.n_dof)          # a deformed state
    R, d = _rotation((0.3, -1.0, 0.4), 0.7), np.array([0.2, -0.1, 0.5])
    f, K = el.internal_force_and_tangent(q)
    f2, K2 = el.internal_force_and_tangent(_rigidly_moved(el, q, R, d))
    T = np.kron(np.eye(el.n_dof // 3), R)
    K, K2 = K.toarray(), K2.toarray()
    assert np.abs(f2 - T @ f).max() <= 1e-9 * np.abs(f).max()
    assert np.abs(K2 - T @ K @ T.T).max() <= 1e-9 * np.abs(K).max()


def test_the_shells_rotation_is_recovered_from_its_nodes():
    s, plate, _ = _hub_and_plate()
    p = s.compile()
    ref = p.corotation_reference(p.q0)
    R = _rotation((1.0, 2.0, -0.5), 0.3)
    body = s._bodies[plate.index]
    q = p.q0.copy()
    q[body.offset:body.offset + body.n] = _rigidly_moved(None, p.q0[body.offset:body.offset + body.n],
                                                        R, np.array([0.1, 0.0, -0.3]))
    (sl, R_fit), = p.corotations(q, ref)
    assert np.abs(R_fit - R).max() <= 1e-12
    assert (sl.start, sl.stop) == (body.offset, body.offset + body.n)


@pytest.mark.parametrize("adaptive", [False, True])
def test_corotated_factors_change_the_iteration_not_the_run(adaptive):
    """A plate swung through ~40 degrees: the joint angle and the plate's coordinates
    with and without co-rotated factors agree to 1e-9 of their ranges at a tight Newton
    tolerance with fixed steps (measured 3e-11), to 3e-8 with error-controlled steps at tolerance
    1e-7 and the Newton tolerance kept at 1e-12 (``newton_fraction`` 0; measured 6e-9: the step
    sizes follow the error estimate of each run's iterates);
    co-rotated, the run needs fewer factorizations."""
    runs = {}
    for corotate in (False, True):
        s, plate, j = _swinging_plate()
        out = s.simulate(0.4, 2e-3, rho_inf=0.9, output_every=5,
                         step_control=StepControl(1e-7, newton_fraction=0.0) if adaptive else None,
                         newton=NewtonOptions(tol=1e-12, factorization_cost=10.0, corotate=corotate))
        assert out.success, out.message
        runs[corotate] = (out.coordinates(plate), out.joint_angle(j), out.stats["n_factorizations"])
        # free floating: the total linear momentum stays zero to round-off with co-rotated
        # factors too (their increments get the common translation that makes the momentum
        # balance exact; without it it drifted by 3e-11 / 1.4e-9 of the plate's momentum here)
        body = s._bodies[plate.index]
        P_plate = np.abs([body.linear_momentum(v) for v in out.v[:, 7:]]).max()
        assert np.abs(out.momentum_linear).max() < 1e-13 * P_plate       # measured 4e-15
    (q0, a0, f0), (q1, a1, f1) = runs[False], runs[True]
    tol = 3e-8 if adaptive else 1e-9
    print(f"adaptive {adaptive}: angle {np.abs(a1 - a0).max() / np.ptp(a0):.1e}, coordinates "
          f"{np.abs(q1 - q0).max() / np.ptp(q0):.1e} of the ranges; factorizations {f0} -> {f1}")
    assert np.degrees(np.ptp(a0)) > 20.0                    # the plate swung
    assert np.abs(a1 - a0).max() <= tol * np.ptp(a0)
    assert np.abs(q1 - q0).max() <= tol * np.ptp(q0)
    assert f1 < f0


def test_corotate_is_validated():
    with pytest.raises(ps.InputError, match="newton.corotate: must be True or False"):
        NewtonOptions(corotate="yes")
