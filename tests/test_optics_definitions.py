"""The optics as optical engineers define them, on the F-DST aperture: the on-axis OPD
2 e_n cos(alpha) with pupil-area weights against the analytic RMS of a defocus on the segmented
aperture, Zernike coefficients in metres of OPD, the aliasing guard of the FFT Strehl ratio,
and the OPD map a run keeps (export, bad input)."""
from __future__ import annotations

import numpy as np
import pytest

from petalsim.errors import InputError
from petalsim.fdst.model import build_model
from petalsim.fdst.observer import FdstObserver
from petalsim.fdst.opd_export import export_opd, opd_map
from petalsim.fdst.optics import obliquity, set_sampling_attrs, write_surface_maps
from petalsim.fdst.presets import get_preset
from petalsim.io.netcdf import ResultsWriter
from petalsim.optics import phase_step, zernike_basis


def along_normal(points, e, f):
    """Points moved by ``e (p,)`` along the ideal paraboloid's unit normal."""
    n = np.column_stack([-points[:, 0] / (2 * f), -points[:, 1] / (2 * f), np.ones(len(points))])
    return points + e[:, None] * n / np.linalg.norm(n, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def aperture():
    sc = get_preset("all-petals").updated({"optics": {"psf": True}})
    obs = FdstObserver(build_model(sc))
    return sc, obs, obs.optics


def reference_points(obs, dense=False):
    rules = [el.surface_rule(8 if dense else 4) for el in
             [obs.m.elements[n] for n in ("C", "A1", "A2", "A3", "A4", "A5", "A6", "A7", "A8")]]
    return np.vstack([r.points.reshape(-1, 3) for r in rules]), rules


def with_opd(points, opd, f):
    """Points whose on-axis OPD is ``opd (p,)``: moved by ``opd / (2 cos alpha)`` along the normal."""
    return along_normal(points, opd / (2.0 * obliquity(points[:, :2], f)), f)


def test_defocus_rms_is_the_analytic_value_on_the_segmented_aperture(aperture):
    """OPD = a (r/R)^2 on the aperture: with piston removed (tip and tilt vanish by the eightfold
    symmetry) its pupil RMS is a sqrt(M4/M0 - (M2/M0)^2), M_k the k-th radial moment of the
    pupil (the shells' plan outline, hub hole and gaps), here from an 8 x 8 rule of projected
    areas; within 1e-4."""
    sc, obs, opt = aperture
    R, f, a = opt.radius, opt.focal_length, 200e-9
    X, _ = reference_points(obs)
    y = with_opd(X, a * (X[:, 0] ** 2 + X[:, 1] ** 2) / R ** 2, f)
    Xd, rules = reference_points(obs, dense=True)
    w = np.concatenate([(r.weights * np.abs(r.normals[..., 2])).ravel() for r in rules])
    rho2 = (Xd[:, 0] ** 2 + Xd[:, 1] ** 2) / R ** 2
    m0, m2, m4 = w.sum(), w @ rho2, w @ rho2 ** 2
    analytic = a * np.sqrt(m4 / m0 - (m2 / m0) ** 2)
    v = opt(y)
    assert v["wavefront_rms"] == pytest.approx(analytic, rel=1e-4)
    # W = 2 e_z on surface areas (the definition replaced) is several per cent off
    e_n, e_z = opt.errors(y)
    old = np.sqrt(opt.w @ opt.remove_ptt(2 * e_z) ** 2 / opt.w.sum())
    assert abs(old / analytic - 1.0) > 0.02


def test_zernike_is_in_metres_of_opd(aperture):
    """A defocus of 50 nm RMS of OPD (Noll 4) comes back as zernike[3] = 50 nm to 1e-8, and the
    surface's coefficients are not exactly half of it (cos(alpha) couples the terms)."""
    sc, obs, opt = aperture
    X, _ = reference_points(obs)
    c = 50e-9
    opd = c * zernike_basis(4, X[:, 0], X[:, 1], opt.radius)[:, 3]
    v = opt(with_opd(X, opd, opt.focal_length))
    assert v["zernike"][3] == pytest.approx(c, rel=1e-8)
    assert np.abs(np.delete(v["zernike"], 3)).max() < 1e-8 * c
    ratio = v["zernike"][3] / v["zernike_surface"][3]
    assert 1.9 < ratio < 2.0 and abs(ratio - 2.0) > 1e-3
    assert abs(v["zernike_surface"][10]) > 1e-4 * c      # spherical appears in the surface's fit


def test_strehl_psf_is_nan_where_the_phase_aliases(aperture):
    """A tilt of 0.1 wave per pixel keeps the FFT Strehl ratio; 2 waves per pixel within a petal
    is aliased: NaN, with the step in psf_phase_step (at least the tilt's; the nearest-point
    band along the element edges makes up to 1.5 times it)."""
    sc, obs, opt = aperture
    lam, pixel = sc.optics.wavelength, opt.grid.pixel
    Xd, _ = reference_points(obs, dense=True)
    f = opt.focal_length
    for waves, finite in ((0.1, True), (2.0, False)):
        y_map = with_opd(Xd, waves * lam / pixel * Xd[:, 0], f)
        v = opt(reference_points(obs)[0], y_map)
        assert waves * (1 - 1e-6) < v["psf_phase_step"] < 1.5 * waves
        assert np.isfinite(v["strehl_psf"]) == finite
    assert v["strehl_psf"] != v["strehl_psf"]


def test_phase_step_ignores_steps_between_parts():
    owner = np.zeros((4, 4), int)
    owner[:, 2:] = 1
    w = np.where(owner == 1, 5.0, 0.0) + 0.1 * np.arange(4)[None, :]
    assert phase_step(w, owner, 1.0) == pytest.approx(0.1)
    owner[0, 0] = -1
    assert phase_step(np.zeros((4, 4)), owner, 1.0) == 0.0


def synthetic_results(sc, opt, obs, opd_of_xy, times=(1.0, 2.0)):
    """A results Dataset with surface maps of the OPD ``opd_of_xy(x, y)`` at ``times``, as a run
    writes them (the integration left out)."""
    w = ResultsWriter(None, {"wavefront_rms": ((), "m", "")})
    set_sampling_attrs(w, sc.optics)
    for t in np.arange(21) * 0.1:                 # outputs every 0.1 s
        w.append(t, {"wavefront_rms": 0.0})
    Xd, _ = reference_points(obs, dense=True)
    y = with_opd(Xd, opd_of_xy(Xd[:, 0], Xd[:, 1]), opt.focal_length)
    write_surface_maps(w, [(t, opt.surface_map(y)) for t in times], sc.optics.pupil_samples)
    return w.dataset()


def test_opd_map_of_the_kept_maps_and_its_bad_input(aperture, tmp_path):
    sc, obs, opt = aperture
    ds = synthetic_results(sc, opt, obs, lambda x, y: 30e-9 * np.ones_like(x) + 1e-8 * x)
    m = opd_map(ds, 2.0)
    assert m.opd.shape == (128, 128) and m.time == 2.0
    assert m.pixel_scale == pytest.approx(2 * opt.radius / 128, rel=1e-15)
    inside = m.transmission > 0
    assert np.all(m.opd[~inside] == 0.0) and np.all(np.isnan(m.surface[~inside]))
    assert set(np.unique(m.segment)) == set(range(10))
    X, Y = np.meshgrid(opt.grid.x, opt.grid.x)
    # linear: exact but in the nearest-point band along the element edges (under a pixel wide)
    assert np.abs(m.opd[inside] - (30e-9 + 1e-8 * X[inside])).max() < 1e-8 * m.pixel_scale
    assert m.rms() < 0.1 * 1e-8 * m.pixel_scale
    assert m.strehl() == pytest.approx(1.0, abs=1e-3)        # the tilt moves the peak off a pixel
    assert opd_map(ds, 1.0, samples=64).opd.shape == (64, 64)
    for kwargs, field in (({"time": 1.5}, "time"), ({"time": 2.0, "samples": 8}, "samples"),
                          ({"time": 2.0, "samples": 100.5}, "samples")):
        with pytest.raises(InputError, match=f"^{field}:") as err:
            opd_map(ds, **kwargs)
        assert "\n" not in str(err.value)
    with pytest.raises(InputError, match="^results:"):
        opd_map(tmp_path / "missing.nc", 1.0)
    pytest.importorskip("astropy")
    paths = export_opd(ds, 2.0, tmp_path / "fits")
    assert [p.name for p in paths] == ["opd.fits", "transmission.fits"]


def test_export_opd_command(aperture, tmp_path, capsys):
    pytest.importorskip("astropy")
    from petalsim.cli import main
    sc, obs, opt = aperture
    ds = synthetic_results(sc, opt, obs, lambda x, y: 1e-7 * x * y)
    ds.to_netcdf(tmp_path / "results.nc", engine="h5netcdf")
    assert main(["export-opd", str(tmp_path / "results.nc"), "--time", "1", "--out", str(tmp_path / "o")]) == 0
    assert (tmp_path / "o" / "opd.fits").is_file() and (tmp_path / "o" / "transmission.fits").is_file()
    capsys.readouterr()
    assert main(["export-opd", str(tmp_path / "results.nc"), "--time", "1", "--samples", "5",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("petalsim: error: --samples: must be a whole number of pixels in 32..2048")
    assert "\n" not in err
