"""Optics: Noll Zernike polynomials against Noll (1976) Table I, orthonormality on the disk, the
least-squares fit on a full disk and on the segmented F-DST aperture, the Strehl ratio by the
extended Marechal approximation against the FFT point-spread function, and segment co-phasing
errors of rigidly displaced petals."""
from __future__ import annotations

import numpy as np
import pytest

from petalsim.fdst.model import build_model
from petalsim.fdst.observer import FdstObserver
from petalsim.fdst.optics import ApertureOptics
from petalsim.fdst.presets import get_preset
from petalsim.optics import (PupilGrid, ZernikeFit, fft_strehl, marechal_strehl, noll_to_nm,
                             zernike, zernike_basis, zernike_name)


def disk_rule(n_r=24, n_t=64):
    """Gauss-Legendre in r (weight r dr) x trapezoid in theta: exact for the polynomial
    degrees used here on the unit disk."""
    x, w = np.polynomial.legendre.leggauss(n_r)
    r, wr = 0.5 * (x + 1.0), 0.5 * w
    t = 2.0 * np.pi * np.arange(n_t) / n_t
    R, T = np.meshgrid(r, t, indexing="ij")
    W = (wr * r)[:, None] * np.full(n_t, 2.0 * np.pi / n_t)[None, :]
    return R.ravel(), T.ravel(), W.ravel()


# Noll 1976, Table I (rho, theta) -> Z_j
NOLL_TABLE = {
    1: lambda r, t: np.ones_like(r),
    2: lambda r, t: 2 * r * np.cos(t),
    3: lambda r, t: 2 * r * np.sin(t),
    4: lambda r, t: np.sqrt(3) * (2 * r ** 2 - 1),
    5: lambda r, t: np.sqrt(6) * r ** 2 * np.sin(2 * t),
    6: lambda r, t: np.sqrt(6) * r ** 2 * np.cos(2 * t),
    7: lambda r, t: np.sqrt(8) * (3 * r ** 3 - 2 * r) * np.sin(t),
    8: lambda r, t: np.sqrt(8) * (3 * r ** 3 - 2 * r) * np.cos(t),
    9: lambda r, t: np.sqrt(8) * r ** 3 * np.sin(3 * t),
    10: lambda r, t: np.sqrt(8) * r ** 3 * np.cos(3 * t),
    11: lambda r, t: np.sqrt(5) * (6 * r ** 4 - 6 * r ** 2 + 1),
    12: lambda r, t: np.sqrt(10) * (4 * r ** 4 - 3 * r ** 2) * np.cos(2 * t),
    13: lambda r, t: np.sqrt(10) * (4 * r ** 4 - 3 * r ** 2) * np.sin(2 * t),
    14: lambda r, t: np.sqrt(10) * r ** 4 * np.cos(4 * t),
    15: lambda r, t: np.sqrt(10) * r ** 4 * np.sin(4 * t),
    22: lambda r, t: np.sqrt(7) * (20 * r ** 6 - 30 * r ** 4 + 12 * r ** 2 - 1),
}


@pytest.mark.parametrize("j", sorted(NOLL_TABLE))
def test_zernike_matches_noll_table(j):
    r, t, _ = disk_rule(8, 16)
    assert np.allclose(zernike(j, r, t), NOLL_TABLE[j](r, t), atol=1e-13)


def test_noll_indices_and_names():
    assert [noll_to_nm(j) for j in (1, 2, 3, 4, 5, 6, 11, 22, 36)] == [
        (0, 0), (1, 1), (1, -1), (2, 0), (2, -2), (2, 2), (4, 0), (6, 0), (7, 7)]
    assert zernike_name(4) == "defocus" and zernike_name(11) == "spherical"
    assert zernike_name(8) == "coma (cos)" and zernike_name(22) == "secondary spherical"
    assert zernike_name(10) == "trefoil (cos)" and zernike_name(16) == "secondary coma (cos)"


def test_orthonormal_on_the_disk_and_unit_rms():
    """Disk average of Z_i Z_j is delta_ij for the first 45 terms (an exact rule): a unit
    coefficient is a unit RMS."""
    r, t, w = disk_rule()
    Z = zernike_basis(45, r * np.cos(t), r * np.sin(t), 1.0)
    G = Z.T @ (Z * w[:, None]) / w.sum()
    assert np.abs(G - np.eye(45)).max() < 1e-12
    assert np.allclose(np.sqrt((Z ** 2 * w[:, None]).sum(axis=0) / w.sum()), 1.0, atol=1e-12)


def test_fit_recovers_coefficients_on_the_disk():
    rng = np.random.default_rng(1)
    r, t, w = disk_rule()
    R = 0.5
    x, y = R * r * np.cos(t), R * r * np.sin(t)
    c = rng.normal(size=36) * 1e-7
    fit = ZernikeFit(x, y, w, R, 36)
    assert fit.condition == pytest.approx(1.0, abs=1e-9)
    assert np.abs(fit.coefficients(zernike_basis(36, x, y, R) @ c) - c).max() < 1e-6 * np.abs(c).max()


@pytest.fixture(scope="module")
def aperture():
    sc = get_preset("all-petals")
    model = build_model(sc)
    obs = FdstObserver(model)
    return sc, obs, obs.optics


def test_fit_on_the_segmented_aperture(aperture):
    """On the F-DST aperture (octagon on a hub ring + eight petals, the shells' 4 x 4 Gauss
    points) the terms are not orthogonal; a surface made of them is still recovered, to round-off
    amplified by at most the stated condition number."""
    sc, obs, opt = aperture
    fit = opt.zfit
    assert 1.0 < fit.condition < 1.5                  # the hub hole: nearly a full disk
    rng = np.random.default_rng(2)
    c = rng.normal(size=36) * 1e-7
    got = fit.coefficients(fit.basis @ c)
    assert np.abs(got - c).max() < 1e-12 * fit.condition * np.abs(c).max() * 1e3
    # the ideal mirror itself has no error
    y = np.vstack([rule.points.reshape(-1, 3) for rule in obs.rules])
    vals = opt(y)
    assert np.abs(vals["zernike"]).max() < 1e-12 and vals["strehl"] == 1.0


def _wavefront_on_grid(n, j, amplitude):
    grid_x = -1.0 + 2.0 / n * (np.arange(n) + 0.5)
    X, Y = np.meshgrid(grid_x, grid_x)
    mask = X ** 2 + Y ** 2 <= 1.0
    W = np.zeros((n, n))
    W[mask] = amplitude * zernike(j, np.hypot(X, Y)[mask], np.arctan2(Y, X)[mask])
    return mask, W


@pytest.mark.parametrize("j", [4, 6, 8, 11])
def test_marechal_against_fft_psf_on_a_disk(j):
    """RMS wavefront error lambda/14 (the Marechal criterion) of one Zernike term: the extended
    Marechal estimate is within 2% of the FFT point-spread function's peak."""
    lam = 633e-9
    mask, W = _wavefront_on_grid(256, j, lam / 14.0)
    sigma = np.sqrt(np.mean(W[mask] ** 2))
    assert sigma == pytest.approx(lam / 14.0, rel=5e-3)          # pixel sampling of a unit term
    s_fft = fft_strehl(mask, W, lam)
    assert s_fft == pytest.approx(float(marechal_strehl(sigma, lam)), rel=0.02)
    assert fft_strehl(mask, np.zeros_like(W), lam) == pytest.approx(1.0, abs=1e-12)


def test_marechal_against_fft_psf_on_the_aperture(aperture):
    """The same on the F-DST pupil grid: the wavefront interpolated from the shells' quadrature
    points onto the pixels (astigmatism + coma, lambda/20 RMS)."""
    sc, obs, opt = aperture
    lam = sc.optics.wavelength
    c = np.zeros(opt.zfit.n_terms)
    c[5], c[7] = 1.0, 0.6
    d = opt.zfit.basis @ c
    W = d * (lam / 20.0) / opt.pupil_rms(d)
    geo = opt.map_geometry
    d_map = zernike_basis(opt.zfit.n_terms, geo.xy[:, 0], geo.xy[:, 1], opt.radius) @ c
    img = opt.grid.image(d_map * (lam / 20.0) / opt.pupil_rms(d))
    s_fft = fft_strehl(opt.grid.mask, img, lam)
    assert s_fft == pytest.approx(float(marechal_strehl(opt.pupil_rms(W), lam)), rel=0.02)


def test_pupil_grid_interpolates_linear_fields_exactly():
    quads = np.array([[[-1, -1], [1, -1], [1, 1], [-1, 1]]], float)
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1, 1, size=(400, 2))
    pts = np.vstack([pts, [[-1, -1], [1, -1], [1, 1], [-1, 1]]])
    g = PupilGrid(1.0, 32, quads, pts)
    assert g.mask.all()
    f = 2.0 + 3.0 * pts[:, 0] - pts[:, 1]
    X, Y = np.meshgrid(g.x, g.x)
    assert np.allclose(g.image(f), 2.0 + 3.0 * X - Y, atol=1e-12)


def _along_normal(points, e, f):
    """Points moved by ``e (p,)`` along the ideal paraboloid's unit normal (first order: their
    normal surface error is ``e``)."""
    n = np.column_stack([-points[:, 0] / (2 * f), -points[:, 1] / (2 * f), np.ones(len(points))])
    return points + e[:, None] * n / np.linalg.norm(n, axis=1, keepdims=True)


def test_segment_errors_vanish_for_a_whole_mirror_plane(aperture):
    """A piston + tip + tilt of the whole mirror is no co-phasing error: every petal's piston
    and slopes stay at zero, and only Noll terms 1-3 appear."""
    sc, obs, opt = aperture
    X = np.vstack([rule.points.reshape(-1, 3) for rule in obs.rules])
    e = 40e-9 + 2e-7 * X[:, 0] - 1e-7 * X[:, 1]
    v = opt(_along_normal(X, e, sc.geometry.focal_length))
    assert np.abs(v["segment_piston"]).max() < 1e-6 * 40e-9
    assert np.abs(np.r_[v["segment_tip"], v["segment_tilt"]]).max() < 1e-6 * 2e-7
    assert np.abs(v["zernike_surface"][3:]).max() < 1e-6 * np.abs(v["zernike_surface"][:3]).max()
    # the OPD is 2 e_n cos(alpha): not quite a plane, its other terms below the obliquity's
    # variation over the aperture (1 - cos(alpha) at the rim) times the plane's
    R, f = sc.geometry.aperture_radius, sc.geometry.focal_length
    rim = 1.0 - 1.0 / np.sqrt(1.0 + (R / (2 * f)) ** 2)
    plane = np.abs(v["zernike"][:3]).max()
    assert 1e-4 * plane < np.abs(v["zernike"][3:]).max() < rim * plane
    assert v["wavefront_rms"] < 2.0 * (40e-9 + 3e-7 * R) * R ** 2 / (8 * f ** 2)


def test_segment_piston_and_tip_of_displaced_petals(aperture):
    """Petal A3 lifted 50 nm along the normal and A5 tipped by 0.1 arcsec: their co-phasing
    errors are the lift and the tip less the whole mirror's best-fit plane there, the plane
    computed here independently (numpy least squares on all samples)."""
    sc, obs, opt = aperture
    X = np.vstack([rule.points.reshape(-1, 3) for rule in obs.rules])
    s3, s5 = opt.segments[2], opt.segments[4]
    e = np.zeros(len(X))
    e[s3] = 50e-9
    ang = np.radians(0.1 / 3600.0)
    e[s5] = ang * (X[s5, 0] - X[s5, 0].mean())
    v = opt(_along_normal(X, e, sc.geometry.focal_length))
    sw = np.sqrt(opt.w)
    G = np.column_stack([np.ones(len(X)), X[:, 0], X[:, 1]])
    plane = G @ np.linalg.lstsq(G * sw[:, None], e * sw, rcond=None)[0]
    r = e - plane
    for k, sl in ((2, s3), (4, s5)):
        Gk = np.column_stack([np.ones(sl.stop - sl.start), X[sl, 0], X[sl, 1]])
        wk = np.sqrt(opt.w[sl])
        ck = np.linalg.lstsq(Gk * wk[:, None], r[sl] * wk, rcond=None)[0]
        cen = opt.w[sl] @ X[sl, :2] / opt.w[sl].sum()
        assert v["segment_piston"][k] == pytest.approx(ck[0] + ck[1:] @ cen, rel=1e-6)
        assert v["segment_tip"][k] == pytest.approx(ck[1], rel=1e-6, abs=1e-9 * ang)
        assert v["segment_tilt"][k] == pytest.approx(ck[2], rel=1e-6, abs=1e-9 * ang)
    assert 0.5 * 50e-9 < v["segment_piston"][2] < 50e-9       # the plane takes a share
    assert 0.5 * ang < v["segment_tip"][4] < ang


def test_pupil_keeps_the_steps_between_segments():
    """Two adjacent squares carrying 0 and 1: every pixel takes its own segment's value (one
    triangulation over both would blend them near the common edge)."""
    quads = np.array([[[-1, -1], [0, -1], [0, 1], [-1, 1]], [[0, -1], [1, -1], [1, 1], [0, 1]]], float)
    rng = np.random.default_rng(4)
    left = np.column_stack([rng.uniform(-0.95, -0.05, 300), rng.uniform(-0.95, 0.95, 300)])
    right = left + [1.0, 0.0]
    pts = np.vstack([left, right])
    g = PupilGrid(1.0, 40, quads, pts, parts=[(np.array([0]), slice(0, 300)), (np.array([1]), slice(300, 600))])
    img = g.image(np.r_[np.zeros(300), np.ones(300)])
    X, _ = np.meshgrid(g.x, g.x)
    assert g.mask.all()
    assert np.all(img[X < 0] == 0.0) and np.allclose(img[X > 0], 1.0, rtol=0, atol=1e-12)
