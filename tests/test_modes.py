"""Modal analysis of the constrained system: a rigid body on a torsional spring against
sqrt(K/J), a petal held at its hinge against the same petal clamped in ShellModel, the rigid-body
modes of the free-floating deployed telescope, and the modes along a run."""
from __future__ import annotations

import numpy as np
import pytest

import petalsim as ps
from petalsim import cli
from petalsim.elements.kirchhoff import KirchhoffShell
from petalsim.fdst.model import build_geometry, build_laminate, build_model
from petalsim.fdst.modes import modes_at_opening
from petalsim.mbs.modes import natural_modes
from petalsim.shell_model import ShellModel

J = np.diag([0.02, 0.03, 0.05])


@pytest.mark.parametrize("offset", [0.0, 0.3])
def test_rigid_body_on_a_torsional_spring(offset):
    """One degree of freedom: omega = sqrt(K / J_axis), J_axis = J_zz + m d^2 (parallel axes)."""
    s = ps.System(gravity=None)
    b = s.add_rigid_body(mass=2.0, inertia=J, position=(offset, 0.0, 0.0))
    hinge = s.add_revolute(s.ground, b, point=(0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0))
    s.add_torsional_spring_damper(hinge, stiffness=7.0, damping=0.3)
    p = s.compile()
    md = natural_modes(p, p.q0, 1)
    expected = np.sqrt(7.0 / (0.05 + 2.0 * offset ** 2)) / (2 * np.pi)
    assert md.frequency[0] == pytest.approx(expected, rel=1e-10)
    assert md.participation([slice(0, 7)])[0, 0] == pytest.approx(1.0, rel=1e-12)


def _held_petal(sc):
    geo, lam = build_geometry(sc), build_laminate(sc)
    mesh = geo.petal_mesh(0)
    _, nodes = geo.hinge_edge_nodes(0)
    P = geo.hinge_points(0)
    s = ps.System(gravity=None)
    shell = s.add_shell(KirchhoffShell(mesh, lam), name="A1")
    ex, ez = geo.edge_tangent(0), np.array([0.0, 0.0, 1.0])
    bracket = s.add_rigid_body(2e-4, np.eye(3) * 1e-6, P.mean(axis=0),
                               orientation=np.column_stack([ex, np.cross(ez, ex), ez]))
    s.attach(shell, bracket, nodes)
    hinge = s.add_revolute(s.ground, bracket, point=P[0], axis=P[1] - P[0])
    s.add_servo(hinge, lambda t: 0.0, lambda t: 0.0, lambda t: 0.0)
    return s.compile(), mesh, lam, nodes


@pytest.mark.parametrize("dense", [True, False])
def test_petal_held_by_a_locked_servo_matches_the_clamped_shell(dense):
    """Petal A1 bonded to its hinge bracket, the hinge locked by a servo: the same first six
    frequencies as ShellModel.modes of the petal clamped on the bracket's nodes (required 0.5%)."""
    problem, mesh, lam, nodes = _held_petal(ps.get_preset("default"))
    ref = ShellModel(mesh, lam)
    ref.clamp(nodes)
    f_ref, _ = ref.modes(6)
    md = natural_modes(problem, problem.q0, 6, dense=dense)
    assert np.abs(md.frequency / f_ref - 1.0).max() < 1e-5
    assert 5.0 < f_ref[0] < 8.0


@pytest.fixture(scope="module")
def free_deployed():
    sc = ps.get_preset("all-petals").updated({"support": "free-floating"})
    sc = sc.updated({"petals": {n: {"drive": "elastic"} for n, _ in sc.petals.items()}})
    return modes_at_opening(build_model(sc), None, 12)


def test_free_floating_deployed_telescope_has_six_rigid_body_modes(free_deployed):
    """Deployed, latched, free-floating: six zero frequencies (three translations, three
    rotations), every other one positive, the first elastic one a petal's."""
    f = free_deployed.frequency
    assert np.abs(f[:6]).max() < 0.01
    assert f[6] > 1.0 and np.all(np.diff(f[6:]) >= 0)
    shares = free_deployed.participation
    assert np.allclose(shares.sum(axis=1), 1.0, atol=1e-9)
    assert shares[6, 1:9].sum() > 0.5                   # the petals carry the first elastic mode


def test_unlatched_elastic_hinge_adds_a_swing_mode():
    """An elastic hinge half open: its petal swings on the spring, the lowest mode, nearly all
    in that petal. Rayleigh's quotient of the rigid swing (no strain: stiffness K; kinetic
    energy: the petal's and bracket's inertia J about the hinge line, from the shell's own mass
    matrix) bounds it from above; the flexibility of the shells in series brings it a little
    below."""
    sc = ps.get_preset("elastic-hinge")
    model = build_model(sc)
    st = modes_at_opening(model, np.r_[0.5 * sc.petals.A1.fold_angle, np.zeros(7)], 3)
    assert st.participation[0, 1] > 0.9
    # rigid swing of A1 about its hinge line, at the folded start (J does not depend on the angle)
    geo = model.geometry
    P = geo.hinge_points(0)
    axis = (P[1] - P[0]) / np.linalg.norm(P[1] - P[0])
    el = model.elements["A1"]
    q = model.system.compile().q0[model.system.coordinate_slice(model.petals[0])].reshape(-1, 3, 3)
    phi = np.cross(axis, q - np.array([P[0], np.zeros(3), np.zeros(3)]))   # d/dtheta of r, r_u, r_v
    J_shell = float(phi.ravel() @ (el.mass_matrix @ phi.ravel()))
    # the bracket: a bar along the hinge line through its centre (model.py), point mass + J
    m_b = sc.mass.hinge_bracket
    J_bracket = m_b * (np.linalg.norm(P[1] - P[0]) ** 2 / 12.0)
    f_rigid = np.sqrt(sc.elastic.stiffness / (J_shell + J_bracket)) / (2 * np.pi)
    assert 0.9 * f_rigid < st.frequency[0] <= f_rigid * (1 + 1e-9)


def test_modes_along_a_run_leave_the_trajectory_unchanged(tmp_path):
    """A short servo run with modes every 0.05 s: the same results as without, bit for bit (the
    analysis does not disturb the integrator; the Newton reuse decisions count work, so that the
    analysis' wall time does not move them), frequencies over time_modes in results.nc, the first at
    t = 0 equal to the folded mirror's at rest (the drive has not started)."""
    base = ps.get_preset("servo").updated({
        "simulation": {"t_end": 0.1, "dt": 2e-3}, "output": {"every": 5, "vtu_every": 0, "plots": False},
        "mesh": {"center_n": 4, "center_n_radial": 3, "petal_n_radial": 3, "petal_n_circ": 4}})
    counted = ps.NewtonOptions(factorization_cost=30.0)   # reuse decisions without the clock
    plain = ps.run(base, newton=counted)
    with_modes = ps.run(base.updated({"modes": {"every": 0.05, "count": 6}}), tmp_path / "o", newton=counted)
    np.testing.assert_array_equal(plain["q0_deformation"].values, with_modes["q0_deformation"].values)
    ds = ps.open_results(tmp_path / "o" / "results.nc")
    assert ds["frequency"].dims == ("time_modes", "mode") and ds["frequency"].attrs["units"] == "Hz"
    np.testing.assert_allclose(ds["time_modes"].values, [0.0, 0.05, 0.1], atol=1e-12)
    rest = modes_at_opening(build_model(base), np.zeros(8), 6)
    np.testing.assert_allclose(ds["frequency"].values[0], rest.frequency, rtol=1e-6)
    assert ds["modal_participation"].shape == (3, 6, 10)


def test_cli_modes(tmp_path, capsys):
    rc = cli.main(["modes", "--preset", "servo", "--deployed", "--count", "4", "--out", str(tmp_path / "m")])
    out = capsys.readouterr().out
    assert rc == 0 and "deployed" in out and out.count(" Hz") == 4
    ds = ps.open_results(tmp_path / "m" / "modes.nc")
    assert ds.sizes["mode"] == 4 and (tmp_path / "m" / "modes.vtu").exists()
    assert cli.main(["modes", "--preset", "servo", "--at-angle", "100"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--at-angle" in err and "0..85 deg" in err


def test_modes_at_chosen_opening_angles():
    """modes.at_angles: one analysis at the first output at or past each angle."""
    sc = ps.get_preset("servo").updated({
        "simulation": {"t_end": 0.6, "dt": 2e-3}, "servo": {"duration": 0.5},
        "output": {"every": 5, "vtu_every": 0, "plots": False},
        "mesh": {"center_n": 4, "center_n_radial": 3, "petal_n_radial": 3, "petal_n_circ": 4},
        "modes": {"at_angles": [30.0, 60.0], "count": 4}})
    ds = ps.run(sc)
    opened = np.degrees(ds["modes_opening_angle"].values[:, 0])
    assert ds.sizes["time_modes"] == 2 and 30.0 <= opened[0] < 40.0 and 60.0 <= opened[1] < 70.0
    assert np.all(ds["frequency"].values > 1.0)
