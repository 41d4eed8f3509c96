"""The F-DST telescope model against independent references and conservation laws."""
import numpy as np
import pytest
import xarray as xr

from petalsim.cli import main
from petalsim.fdst.presets import get_preset
from petalsim.fdst.stream import run_scenario
from petalsim.units import nmm_per_deg_to_nm_per_rad, nmms_per_deg_to_nms_per_rad
from petalsim.fdst.rigid_petal import elastic_hinge_history, petal_inertia

COARSE = {"mesh": {"center_n": 4, "center_n_radial": 2, "center_grading": 1.0, "petal_n_radial": 2,
                   "petal_n_circ": 4, "petal_grading": 1.0}, "output": {"every": 5, "vtu_every": 0}}


def _run(preset, t_end, dt, newton=None, **extra):
    sc = get_preset(preset).updated({**COARSE, "simulation": {"t_end": t_end, "dt": dt}, **extra})
    frames = []
    summary = run_scenario(sc, on_output=lambda f: frames.append((f.time, f.values)), newton=newton)
    assert summary.status == "completed", summary.message
    t = np.array([f[0] for f in frames])
    return t, {k: np.array([f[1][k] for f in frames]) for k in frames[0][1]}


def test_stiff_petal_on_elastic_hinge_follows_rigid_body_ode():
    """I theta'' + c theta' + K theta = 0 (theta still to go), I from the exact petal geometry by
    direct quadrature (0.01336 kg m^2, mass 0.293 kg as docs/model.md states): within 1% of the
    fold angle over 0.3 s with a laminate 4x stiffer than T300/5208 (same density; stiffer
    laminates hit a Newton round-off limit of the index-3 scheme at the hinge-release impulse)."""
    s = 4.0
    stiff = {"material": "custom", "custom": {"E1": 181 * s, "E2": 10.3 * s, "G12": 7.17 * s, "G13": 7.17 * s,
                                              "G23": 3.78 * s, "nu12": 0.28, "density": 1650.0}}
    t, v = _run("elastic-hinge", 0.3, 1e-3, laminate=stiff)
    mass, inertia = petal_inertia(areal_density=1650.0 * 16 * 0.125e-3)
    assert mass == pytest.approx(0.293, rel=2e-3) and inertia == pytest.approx(0.01335, rel=2e-3)
    K, c = nmm_per_deg_to_nm_per_rad(30.0), nmms_per_deg_to_nms_per_rad(25.0)
    theta0 = np.radians(85.0)
    release = get_preset("elastic-hinge").elastic.release_time
    theta_ref, rate_ref = elastic_hinge_history(inertia, K, c, theta0, t, release_time=release)
    err = np.abs(v["hinge_angle"][:, 0] - theta_ref).max() / theta0
    assert err < 0.01
    # the opening rate carries the petal's elastic vibration on top of the rigid rate (~100 deg/s
    # peak); the opening sense is the negative of the rate of the angle still to go
    assert np.degrees(v["opening_rate"][:, 0]).max() == pytest.approx(-np.degrees(rate_ref).min(), rel=0.15)
    np.testing.assert_allclose(v["opening_angle"][:, 0], theta0 - v["hinge_angle"][:, 0], atol=1e-15)
    # the seven other petals are held at their fold angle
    np.testing.assert_allclose(v["hinge_angle"][:, 1:], theta0, atol=1e-8)


@pytest.mark.parametrize("damping", [0.0, 1e-4])
def test_free_floating_single_petal_conserves_momentum_and_center_of_mass(damping):
    """Nothing external acts (the hub is part of the spacecraft): linear and angular momentum stay
    zero (relative to the petal's own momentum scale) and the centre of mass stays put, also with
    the default Kelvin-Voigt structural damping (its resultants vanish for rigid motions)."""
    from petalsim.solvers.generalized_alpha import NewtonOptions
    # the reuse of old Newton factors counted, not timed: what the Newton test leaves of the
    # angular momentum depends on which steps refactorize (undamped: 2.9e-8 of the petal's with
    # one factorization, 2.8e-7 / 4.2e-7 with the 7 / 4 a busy machine's timings can give)
    t, v = _run("strategy-a1", 0.3, 1e-3, newton=NewtonOptions(factorization_cost=30.0),
                laminate={"structural_damping": damping})
    rate = np.abs(v["opening_rate"][:, 0]).max()
    petal_momentum = 0.293 * 0.33 * rate                          # [kg m/s]
    petal_angular_momentum = 0.01336 * rate                       # [kg m^2/s]
    assert np.abs(v["momentum_linear"]).max() < 1e-8 * petal_momentum
    # the linear momentum is exact in every Newton increment; the angular momentum only to what
    # the Newton test (increments below 1e-10 of the mirror's size) leaves of the residual's net
    # moment: 4e-9 (rho_inf 0.9) to 6e-8 (0.8) of the petal's at 1 ms, 1e-11 at 0.5 ms
    assert np.abs(v["momentum_angular"]).max() < 2e-7 * petal_angular_momentum
    assert np.abs(v["center_of_mass"] - v["center_of_mass"][0]).max() < 1e-12
    assert v["pointing_deviation"].max() > 0.0
    assert v["constraint_violation"].max() < 1e-9


def test_symmetric_strategies_disturb_pointing_far_less_than_a_single_petal():
    """The paper's finding (Fig. 21): A1 alone tilts the optical axis; A1+A5 and A1+A3+A5+A7 do not
    (their reaction torques cancel by symmetry), while the axial (z) satellite motion grows with the
    number of petals deployed together (Fig. 22)."""
    out = {name: _run(name, 0.3, 2e-3)[1] for name in ("strategy-a1", "strategy-a1a5", "strategy-a1a3a5a7")}
    p1 = out["strategy-a1"]["pointing_deviation"].max()
    assert p1 > 1e-5                                                  # ~ 20 arcsec after 0.3 s
    for name in ("strategy-a1a5", "strategy-a1a3a5a7"):
        assert out[name]["pointing_deviation"].max() < 1e-6 * p1
    z = {k: np.abs(v["satellite_displacement"][:, 2]).max() for k, v in out.items()}
    assert z["strategy-a1"] < z["strategy-a1a5"] < z["strategy-a1a3a5a7"]


def test_run_cli_writes_results_plots_and_animation(tmp_path):
    out = tmp_path / "run"
    code = main(["run", "--preset", "default", "--out", str(out), "--t-end", "0.04"])
    assert code == 0
    ds = xr.open_dataset(out / "results.nc", engine="h5netcdf")
    assert ds.attrs["status"] == "completed"
    assert ds.time.values[-1] == pytest.approx(0.04)
    assert ds.hinge_angle.attrs["units"] == "rad"
    assert np.all(np.isfinite(ds.q0_deformation.values))
    # at t = 0 the folded start is stress free: no elastic deformation anywhere
    assert np.abs(ds.q0_deformation.values[0]).max() < 1e-12
    assert np.abs(ds.surface_rms.values[0]).max() < 1e-12
    assert (out / "vtu" / "mirror.pvd").exists() and list((out / "plots").glob("*.png"))


def test_default_bracket_mass_changes_no_reported_figure():
    """The paper's hinges are massless: the default hinge brackets (0.2 g each) against brackets
    ten times lighter change every reported peak by less than 0.5% (5 g brackets moved the
    satellite's displacement by 1.9% and the center force by 3.2%)."""
    def peaks(mass):
        _, v = _run("strategy-a1", 0.3, 2e-3, mass={"hinge_bracket": mass})
        return {"satellite z": np.abs(v["satellite_displacement"][:, 2]).max(),
                "Q0": np.abs(v["q0_deformation"][:, 0]).max(), "JQ0": np.abs(v["jq0_deformation"][:, 0]).max(),
                "surface RMS A1": v["surface_rms"][:, 1].max(), "pointing": v["pointing_deviation"].max(),
                "center force": np.abs(v["center_force"]).max(), "hinge torque": np.abs(v["hinge_torque"][:, 0]).max()}
    default = get_preset("strategy-a1").mass.hinge_bracket
    a, b = peaks(default), peaks(default / 10)
    for k in a:
        assert a[k] == pytest.approx(b[k], rel=5e-3), k


def _frames(sc, batch, monkeypatch, **kwargs):
    """Frames of ``sc`` made in groups of ``batch`` (deterministic Newton reuse, SuperLU)."""
    import petalsim.fdst.stream as fdst_stream
    from petalsim.solvers.generalized_alpha import NewtonOptions
    monkeypatch.setattr(fdst_stream, "OUTPUT_BATCH", batch)
    frames = []
    summary = run_scenario(sc, on_output=frames.append,
                           newton=NewtonOptions(factorization_cost=30.0, linear_solver="superlu"), **kwargs)
    return frames, summary


def test_frames_made_in_groups_equal_frames_made_one_by_one(monkeypatch):
    """An elastic hinge held until 20 ms and latching at 0.14 s (a release and a latch switch
    the constraints between an output and the end of its group), with modal analyses every 50
    ms: frames made 16 at a time equal the frames made at once, every value to round-off
    (1e-12 of its largest) and the modes' frequencies to 1e-9, in the same order."""
    sc = get_preset("elastic-hinge").updated({
        **COARSE, "simulation": {"t_end": 0.2, "dt": 1e-3},
        "elastic": {"damping": 1.0, "free_angle_offset": 60.0}, "petals": {"A1": {"start_time": 0.02}},
        "modes": {"every": 0.05, "count": 4}, "output": {"every": 5, "vtu_every": 3}})
    one, s1 = _frames(sc, 1, monkeypatch)
    grouped, s16 = _frames(sc, 16, monkeypatch)
    assert s1.status == s16.status == "completed" and len(one) == len(grouped) == s16.frames
    assert np.all(np.diff([f.time for f in grouped]) > 0)
    for a, b in zip(one, grouped):
        assert a.time == b.time and a.step == b.step
        for k, va in a.values.items():
            va, vb = np.asarray(va, float), np.asarray(b.values[k], float)
            scale = max(np.nanmax(np.abs(va)) if np.any(np.isfinite(va)) else 0.0, 1e-300)
            np.testing.assert_allclose(vb, va, rtol=0, atol=1e-12 * scale, err_msg=k)
        assert (a.surface is None) == (b.surface is None)
        if a.surface is not None:
            np.testing.assert_allclose(b.surface[2], a.surface[2], rtol=0, atol=1e-15)
        assert (a.modes is None) == (b.modes is None)
        if a.modes is not None:
            np.testing.assert_allclose(b.modes.frequency, a.modes.frequency, rtol=1e-9)
    assert sum(f.modes is not None for f in grouped) >= 4
    # every frame reports the constraints of its own moment (with the latch's state of the end
    # of its group, those before the latch reported 0.02-0.36 m)
    assert np.max([f.values["constraint_violation"] for f in grouped]) < 1e-9


def test_a_stop_or_an_error_keeps_every_output_so_far(monkeypatch):
    """A stop after 21 outputs (not a multiple of the group) keeps 21 frames; an error raised by
    ``on_output`` at the 21st frame reaches the caller as that error, after the 20 before it."""
    import petalsim.fdst.stream as fdst_stream
    sc = get_preset("all-petals").updated({**COARSE, "simulation": {"t_end": 0.2, "dt": 2e-3},
                                           "output": {"every": 1, "vtu_every": 0}})
    calls = [0]

    def stop():
        calls[0] += 1
        return calls[0] >= fdst_stream.OUTPUT_BATCH + 5
    frames, summary = _frames(sc, 16, monkeypatch, should_stop=stop)
    assert summary.status == "interrupted"
    assert len(frames) == calls[0] == 21 == summary.frames
    assert np.all(np.diff([f.time for f in frames]) > 0)
    seen = []

    def failing(frame):
        if len(seen) == 20:
            raise ValueError("the user's callback failed")
        seen.append(frame)
    with pytest.raises(ValueError, match="the user's callback failed"):
        run_scenario(sc, on_output=failing)
    assert len(seen) == 20
