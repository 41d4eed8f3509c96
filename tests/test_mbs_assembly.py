"""Fast paths of the compiled model (petalsim.mbs.assembly) against the direct formulas.

- shell damping ``beta K(q) q'`` from the central difference of two force calls, against the
  assembled tangent times ``q'`` (stressed shell, general and rigid-rotation velocities);
- the vectorized first-order constraint evaluation (attachments, rigid-rigid revolutes, servo
  angles), the stacked kernel call over all shells, and the residual built on them, against the
  per-constraint and per-shell evaluation;
- the row layout (known before compiling, owned by the compiled model, nothing written into the
  system's objects), switching one compiled model's constraints, and the per-shell fallback.
"""
import numpy as np
import pytest

import petalsim as ps
from petalsim.mbs.shell_group import ShellBlock
from petalsim.mbs.bodies import ShellBody
from petalsim.mesh import rectangle


def _plate(nx=3, ny=2, h=2e-3, origin=(0.0, 0.0)):
    mesh = rectangle(0.6, 0.3, nx, ny, origin=origin)
    lam = ps.Laminate.isotropic(70e9, 0.3, 2700.0, h)
    return mesh, ps.KirchhoffShell(mesh, lam)


def test_shell_damping_is_kelvin_voigt_in_the_same_pass():
    """The residual's shell force is f(q) + beta K_mat(q) v: at the stress-free reference that is
    beta K v (stiffness proportional); on a stressed shell a rigid rotation rate gives no damping
    force (the full tangent's geometric part would: a spurious torque)."""
    mesh, el = _plate()
    rng = np.random.default_rng(3)
    body = ShellBody("p", el, damping=1e-3)
    sh = ShellBlock(body, np.zeros(3))
    v = rng.standard_normal(el.n_dof)
    _, K0 = el.internal_force_and_tangent(el.q_ref)
    got = sh.force(el.q_ref, v) - el.internal_force(el.q_ref)
    assert np.abs(got - 1e-3 * (K0 @ v)).max() <= 1e-10 * np.abs(1e-3 * (K0 @ v)).max()
    q = el.q_ref + 2e-3 * rng.standard_normal(el.n_dof)           # strongly stressed
    w = np.array([0.4, -1.1, 0.7])
    rigid = np.cross(w, q.reshape(-1, 3))
    rigid[body.position_dofs[:, 0] // 3] = np.cross(w, q[body.position_dofs])
    f = el.internal_force(q)
    _, K = el.internal_force_and_tangent(q)
    d_rigid = sh.force(q, rigid.ravel()) - f
    assert np.abs(d_rigid).max() < 1e-9 * 1e-3 * np.abs(K @ rigid.ravel()).max()
    d = sh.force(q, v) - f
    assert np.abs(d - el._evaluate(q, False, v, 1e-3, elastic=False, backend="reference")[0]).max() \
        <= 1e-10 * np.abs(d).max()
    # zero velocity: the force alone, exactly
    assert np.array_equal(sh.force(q, np.zeros(el.n_dof)), el.internal_force(q))


def _system():
    s = ps.System(gravity=(0.0, 0.0, -9.81))
    mesh, el = _plate(origin=(0.1, -0.15))
    hub = s.add_rigid_body(2.0, np.diag([0.02, 0.03, 0.04]), (0.0, 0.0, 0.0))
    arm = s.add_rigid_body(1.0, np.diag([0.01, 0.02, 0.02]), (0.05, 0.0, 0.0))
    plate = s.add_shell(el, damping=1e-4)
    s.fix(hub)
    j = s.add_revolute(hub, arm, point=(0.02, 0.0, 0.0), axis=(0.0, 1.0, 0.0))
    s.add_servo(j, lambda t: 0.3 * t * t, lambda t: 0.6 * t, lambda t: 0.6)
    s.attach(plate, arm, nodes="u0")
    mesh2, el2 = _plate(2, 2, origin=(0.1, 0.2))
    plate2 = s.add_shell(el2, damping=2e-4)              # a second shell: the stacked kernel call
    s.attach(plate2, arm, nodes="u0")
    return s, j


def test_batched_constraints_and_residual_match_the_direct_evaluation():
    model = _system()[0].compile()
    assert model.batch.attachments is not None and model.batch.revolutes is not None and len(model.batch.angles) == 1
    assert model.shell_group is not None
    rng = np.random.default_rng(7)
    n, m = model.n, model.m
    q = model.q0 + 1e-3 * rng.standard_normal(n)
    v, a, lam = rng.standard_normal(n), rng.standard_normal(n), rng.standard_normal(m)
    t = 0.4
    r, phi = model.residual(t, q, v, a, lam)
    r0 = np.zeros(n)
    g = model.group
    F = g.inertial_force(q, v, a)
    F[:, :3] -= g.mass[:, None] * model.g
    np.add.at(r0, g.idx, F)
    for sh in model.shells:
        el = sh.body.element
        f = el._evaluate(q[sh.sl], False, backend="reference")[0]
        fd = el.damping_force(q[sh.sl], v[sh.sl], sh.beta)
        r0[sh.sl] += sh.M @ a[sh.sl] + f - sh.fg + fd
    phi0 = np.zeros(m)
    for c, rows in zip(model.constraints, model.rows.of):
        val, jd, _ = c.evaluate(q[c.gdofs], t)
        phi0[rows.rows] = val
        np.add.at(r0, rows.gcols, jd * lam[rows.grows])
    assert np.abs(phi - phi0).max() < 1e-14
    assert np.abs(r - r0).max() < 1e-9 * np.abs(r0).max()
    # the residual's fused shell pass is the stacked kernel's M a + f - f_g to the bit
    grp = model.shell_group
    fused, stacked = np.zeros(n), np.zeros(n)
    grp.add_residual(q, v, a, fused)
    stacked[grp.idx] += grp.residual_part(q, v, a)
    assert np.array_equal(fused, stacked) and np.abs(stacked).max() > 0
    # the stacked strain energies: each shell's, by the NumPy reference path
    U = model.shell_group.strain_energies(q)
    U0 = [sh.body.element.strain_energy(q[sh.sl], backend="reference") for sh in model.shells]
    assert min(U0) > 0 and np.allclose(U, U0, rtol=1e-12, atol=0)
    assert np.array_equal(model.constraint_residual(t, q), phi)
    # the joint angle reference follows accepted states exactly as the per-joint path does
    j = model.joints[0]
    model.after_step(t, q, v, a, lam)
    ref_batch = j.ref
    j.accept(q[j.gdofs])
    assert abs(ref_batch - j.ref) < 1e-15


def test_batched_servo_follows_its_law():
    s, j = _system()
    out = s.simulate(0.2, 1e-3, output_every=50)
    assert out.success
    assert out.steps["constraint_violation"].max() < 1e-10
    assert np.allclose(out.joint_angle(j), 0.3 * out.time ** 2, atol=1e-11)


def test_framed_joint_acceleration_output_equals_the_jet_hessian():
    """The output's joint acceleration of a framed revolute (closed-form gradients, the curvature
    term by a central difference along v) against the Jet path's exact Hessian: 1e-8 at random
    states of two free rigid bodies."""
    import petalsim as ps
    from petalsim.mbs.diagnostics import framed_angle_rates
    s = ps.System(gravity=None)
    a = s.add_rigid_body(3.0, np.diag([0.2, 0.3, 0.4]), (0.0, 0.0, 0.0))
    b = s.add_rigid_body(1.0, np.diag([0.1, 0.1, 0.05]), (0.5, 0.0, 0.0))
    s.add_revolute(a, b, point=(0.25, 0.0, 0.0), axis=(0.0, 0.3, 1.0))
    p = s.compile()
    (j,) = p.joints
    assert j.mode == "framed"
    rng = np.random.default_rng(4)
    for _ in range(5):
        x = p.q0[j.gdofs] + 0.05 * rng.normal(size=len(j.gdofs))
        v, acc = rng.normal(size=len(x)), rng.normal(size=len(x))
        th = j.angle(x, True)
        ref = th.jac[0] @ acc + v @ th.hess_or_zero()[0] @ v
        ang, rate, got = framed_angle_rates(j, x, v, acc)
        assert got == pytest.approx(ref, rel=1e-8, abs=1e-12)
        assert rate == pytest.approx(th.jac[0] @ v, rel=1e-12) and ang == pytest.approx(th.val[0], abs=1e-14)


def test_batched_joint_outputs_equal_the_per_joint_ones():
    """Two framed revolutes in one RevoluteBatch: the output's batched angles, rates and
    accelerations equal the per-joint path (closed-form gradients + Jet-free curvature) to 1e-8."""
    import petalsim as ps
    from petalsim.mbs.diagnostics import batch_angle_rates, framed_angle_rates
    s = ps.System(gravity=None)
    a = s.add_rigid_body(3.0, np.diag([0.2, 0.3, 0.4]), (0.0, 0.0, 0.0))
    b = s.add_rigid_body(1.0, np.diag([0.1, 0.1, 0.05]), (0.5, 0.0, 0.0))
    c = s.add_rigid_body(1.0, np.diag([0.1, 0.15, 0.2]), (0.0, 0.5, 0.0))
    s.add_revolute(a, b, point=(0.25, 0.0, 0.0), axis=(0.0, 0.3, 1.0))
    s.add_revolute(a, c, point=(0.0, 0.25, 0.0), axis=(1.0, 0.0, 0.2))
    p = s.compile()
    assert p.batch.revolutes is not None and len(p.batch.revolutes.joints) == 2
    rng = np.random.default_rng(5)
    q = p.q0 + 0.05 * rng.normal(size=p.n)
    v, acc = rng.normal(size=p.n), rng.normal(size=p.n)
    got = batch_angle_rates(p.batch.revolutes, q, v, acc)
    for j in p.joints:
        g = j.gdofs
        want = framed_angle_rates(j, q[g], v[g], acc[g])
        assert got[id(j)] == pytest.approx(want, rel=1e-8, abs=1e-12)


def _switched_system():
    """Two rigid links on revolutes, one servo, one spring with a latch and a release latch (the
    switched constraints after the system's own), and a shell fixed at a node set."""
    s = ps.System(gravity=(0.0, 0.0, -9.81))
    a = s.add_rigid_body(1.0, np.diag([0.01, 0.02, 0.02]), (0.1, 0.0, 0.0))
    b = s.add_rigid_body(1.0, np.diag([0.01, 0.02, 0.02]), (0.3, 0.0, 0.0))
    ja = s.add_revolute(s.ground, a, point=(0.0, 0.0, 0.0), axis=(0.0, 1.0, 0.0))
    jb = s.add_revolute(a, b, point=(0.2, 0.0, 0.0), axis=(0.0, 1.0, 0.0))
    servo = s.add_servo(ja, lambda t: 0.1 * t)
    s.add_torsional_spring_damper(jb, 1.0, 0.01, target_angle=0.5, latch=True, start_time=0.1)
    _, el = _plate(2, 2, origin=(1.0, 0.0))
    plate = s.add_shell(el)
    fix = s.fix(plate, nodes="u0")
    return s, (ja, jb), (servo, fix)


def test_layout_before_compile_equals_the_assembly_rows_and_compile_writes_nothing_into_the_system():
    s, joints, cons = _switched_system()
    before = s.layout()
    objects = s._constraints + s._forces + [c for f in s._forces for c in (f.lock, f.hold) if c is not None]
    attrs = [set(vars(o)) for o in objects]
    model = s.compile()
    assert [set(vars(o)) for o in objects] == attrs
    assert model.layout() == before
    # rows: 2 normalizations, the two revolutes (5 each), the servo, the 9 x 3 fixed coordinates,
    # then the spring's latch and release latch
    assert before.joint_rows == {joints[0].index: (2, 5), joints[1].index: (7, 5)}
    assert before.constraint_rows == {cons[0].index: (12, 1), cons[1].index: (13, 27)}
    assert model.m == 42
    lock, hold = s._forces[0].lock, s._forces[0].hold
    assert (model.rows.rows_of(lock).row0, model.rows.rows_of(hold).row0) == (40, 41)


def test_set_active_switches_one_compiled_model_only():
    s, _, _ = _switched_system()
    lock, hold = s._forces[0].lock, s._forces[0].hold
    one, two = s.compile(), s.compile()
    assert not one.is_active(lock) and one.is_active(hold)
    inactive = one.inactive_rows()
    assert inactive[40] and not inactive[41] and inactive.sum() == 1
    one.set_active(lock, True)
    one.set_active(hold, False)
    assert one.inactive_rows()[41] and not one.inactive_rows()[40]
    assert np.array_equal(two.inactive_rows(), inactive)
    assert np.array_equal(s.compile().inactive_rows(), inactive)
    # a switched-off row's multiplier enters the iteration matrix's diagonal, the active one not
    q, z = one.q0, np.zeros(one.n)
    A = one.iteration_matrix(0.0, q, z, z, np.zeros(one.m), 1.0, 0.0, 0.0, 1.0).toarray()
    assert A[one.n + 41, one.n + 41] == 1.0 and A[one.n + 40, one.n + 40] == 0.0


def test_shells_that_do_not_stack_are_evaluated_one_by_one_and_say_why(caplog):
    s = ps.System(gravity=None)
    _, el = _plate(2, 2)
    _, el2 = _plate(2, 2, origin=(0.7, 0.0))
    el2._backend = "reference"
    s.add_shell(el)
    s.add_shell(el2)
    with caplog.at_level("INFO", logger="petalsim.mbs.residual"):
        model = s.compile()
    assert model.shell_group is None and not model.has_shell_group
    assert "not all shells use the compiled KirchhoffShell kernel" in caplog.text
