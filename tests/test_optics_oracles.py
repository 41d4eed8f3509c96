"""petalsim's optics against poppy and hcipy (skipped where they are not installed; CI installs
the ``optics`` extra): the Noll basis, the least-squares fit, the FFT Strehl ratio, and the
exported FITS files read back by ``poppy.FITSOpticalElement`` giving petalsim's RMS and Strehl
ratio to 1e-10."""
from __future__ import annotations

import numpy as np
import pytest

from petalsim.optics import ZernikeFit, fft_strehl, zernike, zernike_basis

poppy = pytest.importorskip("poppy")
hcipy = pytest.importorskip("hcipy")
fits = pytest.importorskip("astropy.io.fits")
u = pytest.importorskip("astropy.units")

WAVELENGTH = 633e-9


def disk_points(n=600, seed=0):
    rng = np.random.default_rng(seed)
    return np.sqrt(rng.uniform(0, 1, n)), rng.uniform(0, 2 * np.pi, n)


def test_noll_basis_equals_poppys_and_hcipys():
    rho, theta = disk_points()
    R = 0.5
    x, y = R * rho * np.cos(theta), R * rho * np.sin(theta)
    ours = zernike_basis(45, x, y, R)
    theirs = np.array(poppy.zernike.zernike_basis(nterms=45, rho=rho, theta=theta, outside=0)).T
    assert np.abs(ours - theirs).max() < 1e-12
    grid = hcipy.CartesianGrid(hcipy.UnstructuredCoords([x, y]))
    basis = hcipy.make_zernike_basis(45, 2 * R, grid, starting_mode=1, ansi=False)
    assert np.abs(ours - np.asarray(basis.transformation_matrix)).max() < 1e-12


def test_least_squares_fit_equals_hcipys_on_a_gapped_domain():
    """On a disk with a hub hole and a gap (non-orthogonal terms) ZernikeFit with equal weights is
    hcipy's least-squares ``coefficients_for`` to 1e-12."""
    rho, theta = disk_points(2000, 1)
    keep = (rho > 0.2) & (np.abs(np.sin(theta)) > 0.05)
    R = 0.5
    x, y = R * rho[keep] * np.cos(theta[keep]), R * rho[keep] * np.sin(theta[keep])
    rng = np.random.default_rng(2)
    d = zernike_basis(36, x, y, R) @ rng.normal(size=36) + 0.1 * rng.normal(size=x.size)
    ours = ZernikeFit(x, y, np.ones(x.size), R, 36).coefficients(d)
    grid = hcipy.CartesianGrid(hcipy.UnstructuredCoords([x, y]))
    basis = hcipy.make_zernike_basis(36, 2 * R, grid, starting_mode=1, ansi=False)
    theirs = basis.coefficients_for(hcipy.Field(d, grid), dampening_factor=0)
    assert np.abs(ours - theirs).max() < 1e-10 * np.abs(ours).max()


def fits_element(opd, mask, pixel_scale):
    h = fits.Header()
    h["BUNIT"], h["PIXELSCL"] = "meter", pixel_scale
    return poppy.FITSOpticalElement(
        opd=fits.HDUList([fits.PrimaryHDU(opd, header=h)]),
        transmission=fits.HDUList([fits.PrimaryHDU(mask.astype(float), header=h)]),
        planetype=poppy.poppy_core.PlaneType.pupil)


def poppy_strehl(element, n, diameter, wavelength=WAVELENGTH):
    """Peak of poppy's FFT PSF (oversampling 4) of ``element`` over that of its transmission
    alone."""
    def peak(optic):
        osys = poppy.OpticalSystem(oversample=4, npix=n, pupil_diameter=diameter * u.m)
        osys.add_pupil(optic)
        osys.add_image()
        return osys.calc_psf(wavelength * u.m, normalize="first")[0].data.max()
    flat = poppy.FITSOpticalElement(transmission=fits.HDUList([fits.PrimaryHDU(element.amplitude)]),
                                    pixelscale=element.pixelscale.to_value(u.m / u.pix),
                                    planetype=poppy.poppy_core.PlaneType.pupil)
    return peak(element) / peak(flat)


@pytest.mark.parametrize("j, waves", [(4, 1 / 14), (6, 1 / 10), (8, 1 / 20), (11, 1 / 14)])
def test_fft_strehl_equals_poppys(j, waves):
    n, R = 128, 0.5
    c = -1.0 + 2.0 / n * (np.arange(n) + 0.5)
    X, Y = np.meshgrid(c, c)
    mask = X ** 2 + Y ** 2 <= 1.0
    opd = np.where(mask, waves * WAVELENGTH * zernike(j, np.hypot(X, Y), np.arctan2(Y, X)), 0.0)
    ours = fft_strehl(mask, opd, WAVELENGTH)
    theirs = poppy_strehl(fits_element(opd, mask, 2 * R / n), n, 2 * R)
    assert ours == pytest.approx(theirs, rel=1e-10)
    assert 0.5 < ours < 1.0


def test_exported_fits_in_poppy_gives_petalsims_rms_and_strehl(tmp_path):
    """The F-DST aperture with astigmatism, coma and a petal piston (lambda/20 RMS), exported by
    export_opd and read by poppy.FITSOpticalElement: the same arrays, the same pixel scale, the
    RMS (piston/tip/tilt removed with poppy's own Zernike terms) and the FFT Strehl ratio of
    petalsim's OpdMap to 1e-10."""
    from petalsim.fdst.model import build_model
    from petalsim.fdst.observer import FdstObserver
    from petalsim.fdst.opd_export import export_opd, opd_map
    from petalsim.fdst.presets import get_preset
    from test_optics_definitions import synthetic_results

    sc = get_preset("all-petals")
    obs = FdstObserver(build_model(sc))
    opt = obs.optics
    R = opt.radius

    def opd_of_xy(x, y):
        Z = zernike_basis(8, x, y, R)
        return WAVELENGTH / 20 * (Z[:, 5] + 0.6 * Z[:, 7]) + 5e-9 * (np.arctan2(y, x) > 2.9)

    ds = synthetic_results(sc, opt, obs, opd_of_xy, times=(1.0,))
    m = opd_map(ds, 1.0)
    opd_path, transmission_path = export_opd(ds, 1.0, tmp_path)
    el = poppy.FITSOpticalElement(opd=str(opd_path), transmission=str(transmission_path),
                                  planetype=poppy.poppy_core.PlaneType.pupil)
    assert np.array_equal(el.opd, m.opd) and np.array_equal(el.amplitude, m.transmission)
    assert el.pixelscale.to_value(u.m / u.pix) == m.pixel_scale
    header = fits.getheader(opd_path)
    assert header["BUNIT"] == "meter" and header["DIAM"] == 2 * R and header["MAPTIME"] == 1.0
    assert header["WAVELEN"] == sc.optics.wavelength
    n = el.opd.shape[0]
    # poppy's pupil coordinates with the radius passed explicitly (the disk of the aperture)
    c = (np.arange(n) + 0.5 - 0.5 * n) * m.pixel_scale / R
    X, Y = np.meshgrid(c, c)
    inside = el.amplitude > 0
    ptt = np.array(poppy.zernike.zernike_basis(nterms=3, rho=np.hypot(X, Y), theta=np.arctan2(Y, X),
                                               outside=0))[:, inside].T
    d = el.opd[inside]
    poppy_rms = np.sqrt(np.mean((d - ptt @ np.linalg.lstsq(ptt, d, rcond=None)[0]) ** 2))
    assert poppy_rms == pytest.approx(m.rms(), rel=1e-10)
    assert poppy_strehl(el, n, m.diameter, m.wavelength) == pytest.approx(m.strehl(), rel=1e-10)
    assert 0.5 < m.strehl() < 0.99


def test_readme_poppy_and_hcipy_examples_run(tmp_path, monkeypatch):
    """The README's two loading examples run on an exported map: poppy's PSF on the 2 arcsec
    field (4 x oversampled), hcipy's grid with petalsim's pixel centres."""
    import re
    from pathlib import Path

    from petalsim.fdst.model import build_model
    from petalsim.fdst.observer import FdstObserver
    from petalsim.fdst.opd_export import export_opd
    from petalsim.fdst.presets import get_preset
    from test_optics_definitions import synthetic_results

    sc = get_preset("all-petals")
    obs = FdstObserver(build_model(sc))
    R = obs.optics.radius
    ds = synthetic_results(sc, obs.optics, obs, lambda x, y: 20e-9 * zernike_basis(6, x, y, R)[:, 5],
                           times=(1.5,))
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out").mkdir()
    export_opd(ds, 1.5, "out/opd")
    text = (Path(__file__).parents[1] / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    poppy_block = next(b for b in blocks if "FITSOpticalElement" in b)
    hcipy_block = next(b for b in blocks if "make_pupil_grid" in b)
    scope = {}
    exec(compile(poppy_block, "README.md", "exec"), scope)
    assert scope["psf"][0].data.shape == (800, 800) and np.isfinite(scope["psf"][0].data).all()
    scope = {}
    exec(compile(hcipy_block, "README.md", "exec"), scope)
    x = np.unique(np.asarray(scope["grid"].x))
    assert np.allclose(x, (np.arange(128) + 0.5 - 64) * 2 * R / 128, atol=1e-15)
    assert scope["zernike"].num_modes == 36 and np.isfinite(np.asarray(scope["wf"].electric_field)).all()
