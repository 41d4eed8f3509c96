"""Surface figures are area integrals (petalsim.fdst.metrics): checked against analytic ones."""
import numpy as np
import pytest

import petalsim as ps
from petalsim.fdst import mesh as fmesh
from petalsim.elements import KirchhoffShell
from petalsim.fdst import metrics as mt

F, RC, AP = 1.0, 0.175, 0.5


def _petal_region_integral(fn, n=400):
    """``int fn(r) dA`` over the exact petal A1 region on z = r^2/(4f) (polar quadrature)."""
    xe = RC * np.cos(np.pi / 8)
    px, pw = np.polynomial.legendre.leggauss(n)
    phi, wphi = (np.pi / 8) * px, (np.pi / 8) * pw
    r0 = xe / np.cos(phi)
    r = r0[:, None] + (AP - r0[:, None]) * 0.5 * (px[None, :] + 1)
    wr = 0.5 * (AP - r0)[:, None] * pw[None, :]
    dA = wphi[:, None] * wr * r * np.sqrt(1 + r ** 2 / (4 * F ** 2))
    return float((dA * fn(r)).sum()), float(dA.sum())


@pytest.mark.parametrize("n, tol", [((6, 8, 1.3), 5e-3), ((4, 4, 1.0), 1e-2)])
def test_area_weighted_rms_of_a_defocus_equals_its_integral(n, tol):
    """The deviation of a paraboloid of focal length 1.001 f from the ideal one over petal A1:
    the quadrature-point RMS equals the exact area integral within 0.5% on the default mesh (1%
    on a 4 x 4 mesh, whose rim is a polygon of four chords) (an average over nodes, whose areas
    differ ninefold on a graded petal, does not)."""
    mesh = fmesh.paraboloid_petal(F, RC, AP, n[0], n[1], 0, n[2])
    el = KirchhoffShell(mesh, ps.Laminate.isotropic(E=1e9, nu=0.3, density=1.0, thickness=1e-3))
    rule = el.surface_rule(4)
    f2 = 1.001 * F
    X = rule.points.reshape(-1, 3)
    y = X.copy()
    r2 = X[:, 0] ** 2 + X[:, 1] ** 2
    y[:, 2] = r2 / (4 * f2)
    d = mt.paraboloid_deviation(y, F)
    got = mt.weighted_rms(d, rule.weights.ravel())
    exact_d = lambda r: (r * r / (4 * f2) - r * r / (4 * F)) / np.sqrt(1 + r * r / (4 * F ** 2))
    I2, A = _petal_region_integral(lambda r: exact_d(r) ** 2)
    assert got == pytest.approx(np.sqrt(I2 / A), rel=tol)
    assert rule.weights.sum() == pytest.approx(A, rel=tol)
    # nodes are not an area rule: the plain nodal mean misses by far more on the graded petal
    rn = np.linalg.norm(mesh.chart, axis=1)
    nodal = np.sqrt(np.mean(exact_d(rn) ** 2))
    if n[2] != 1.0:
        assert abs(nodal / np.sqrt(I2 / A) - 1) > 0.02


def test_piston_tip_tilt_removal_and_rigid_fit():
    rng = np.random.default_rng(4)
    xy = rng.uniform(-0.5, 0.5, (500, 2))
    w = rng.uniform(0.5, 2.0, 500)
    d = 3e-6 + 2e-6 * xy[:, 0] - 1e-6 * xy[:, 1]
    assert mt.weighted_rms(d, w, xy) < 1e-18
    assert mt.weighted_rms(d, w) > 1e-6
    # a rigidly moved surface has zero RMS after the best fit, whatever the weights
    X = np.column_stack([xy, (xy ** 2).sum(1) / 4])
    N = np.tile([0.0, 0.0, 1.0], (500, 1))
    from scipy.spatial.transform import Rotation
    Q = Rotation.from_rotvec([0.3, -0.2, 0.9]).as_matrix()
    assert mt.surface_rms(X, N, X @ Q.T + [0.1, 2.0, -3.0], w) < 1e-13


def test_piston_tip_tilt_removed_rms_equals_the_least_squares_residual():
    """The compiled PTT-removed RMS equals the weighted least-squares residual by QR (lstsq) to
    1e-9, also when the plane is 1e6 times the residual (no cancellation in the second pass)."""
    rng = np.random.default_rng(11)
    xy = rng.uniform(-0.5, 0.5, (800, 2)) + [0.3, -0.1]
    w = rng.uniform(0.5, 2.0, 800)
    rough = 1e-9 * rng.standard_normal(800)
    for plane in (0.0, 1e-3):
        d = plane * (1.0 + 2.0 * xy[:, 0] - 3.0 * xy[:, 1]) + rough
        G = np.column_stack([np.ones(800), xy]) * np.sqrt(w)[:, None]
        c, *_ = np.linalg.lstsq(G, d * np.sqrt(w), rcond=None)
        ref = np.sqrt(np.sum((d * np.sqrt(w) - G @ c) ** 2) / w.sum())
        assert mt.weighted_rms(d, w, xy) == pytest.approx(ref, rel=1e-9)
    assert mt.weighted_rms(rough, w) == pytest.approx(np.sqrt(np.sum(w * rough ** 2) / w.sum()), rel=1e-12)


def test_batched_surface_rms_equals_one_at_a_time():
    """The output's batched rigid fits: each surface's RMS equals :func:`surface_rms` (1e-12),
    a rigidly moved one is zero, a bent one is not."""
    from scipy.spatial.transform import Rotation
    rng = np.random.default_rng(8)
    items = []
    for k in range(4):
        xy = rng.uniform(-0.5, 0.5, (200 + 50 * k, 2))
        X = np.column_stack([xy, (xy ** 2).sum(1) / 4])
        N = np.tile([0.0, 0.0, 1.0], (len(X), 1))
        w = rng.uniform(0.5, 2.0, len(X))
        Q = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
        x = X @ Q.T + rng.normal(size=3)
        if k % 2:
            x = x + 1e-4 * (xy[:, :1] ** 2) @ Q[:, 2:].T          # a bend along the normal
        items.append((X, N, x, w))
    got = mt.surface_rms_many(items)
    want = [mt.surface_rms(*it) for it in items]
    assert got == pytest.approx(want, rel=1e-12, abs=1e-15)
    assert got[0] < 1e-13 and got[2] < 1e-13 and got[1] > 1e-6 and got[3] > 1e-6


def test_compiled_quadrature_positions_equal_the_rule():
    """The output path's stacked quadrature points (two rules, the second's coefficient rows
    offset) equal :meth:`SurfaceRule.positions` of each at a deformed state, to 1e-15."""
    from petalsim.fdst._metrics_numba import quadrature_positions_kernel
    rng = np.random.default_rng(3)
    rules, qs = [], []
    for n in ((4, 4, 1.0), (6, 8, 1.3)):
        mesh = fmesh.paraboloid_petal(F, RC, AP, n[0], n[1], 0, n[2])
        el = KirchhoffShell(mesh, ps.Laminate.isotropic(E=1e9, nu=0.3, density=1.0, thickness=1e-3))
        rules.append(el.surface_rule(4))
        qs.append(el.q_ref + 1e-3 * rng.standard_normal(el.n_dof))
    offset = qs[0].size // 3
    shape = np.ascontiguousarray(np.vstack([r.shape for r in rules]))
    ecoef = np.ascontiguousarray(np.vstack([rules[0].ecoef, rules[1].ecoef + offset]), dtype=np.int64)
    out = np.empty((shape.shape[0] * shape.shape[1], 3))
    quadrature_positions_kernel(np.concatenate(qs).reshape(-1, 3), ecoef, shape, out)
    ref = np.vstack([r.positions(q) for r, q in zip(rules, qs)])
    assert np.abs(out - ref).max() < 1e-15 * np.abs(ref).max() + 1e-15


def test_rigid_fits_recover_known_rigid_motions():
    """The NumPy Kabsch fit that the compiled surface and co-rotation kernels are written after
    (petalsim.mbs.rotation.rigid_fits) recovers two known rigid motions to 1e-12, weights and
    all."""
    from scipy.spatial.transform import Rotation

    from petalsim.mbs.rotation import rigid_fits
    rng = np.random.default_rng(7)
    items, truth = [], []
    for rotvec, shift in (([0.3, -0.2, 0.9], [0.1, 2.0, -3.0]), ([-1.2, 0.4, 0.1], [0.0, -0.5, 0.2])):
        X = rng.uniform(-1.0, 1.0, (50, 3))
        Q = Rotation.from_rotvec(rotvec).as_matrix()
        items.append((X, X @ Q.T + shift, rng.uniform(0.5, 2.0, 50)))
        truth.append((Q, np.array(shift)))
    R, t = rigid_fits(items)
    for k, (Q, shift) in enumerate(truth):
        assert np.abs(R[k] - Q).max() < 1e-12 and np.abs(t[k] - shift).max() < 1e-12


def _synthetic_run():
    """A Dataset of four outputs: A1 opens and deploys at t = 0.2 s, A2 reads deployed without
    moving (a held petal at its stop), the others stay folded; Q0 peaks (in magnitude) on A3."""
    import xarray as xr

    from petalsim.fdst.names import PETALS
    t = np.array([0.0, 0.1, 0.2, 0.3])
    angle = np.zeros((4, 8))
    angle[:, 0] = [0.0, 0.5, 1.48, 1.48]
    deployed = np.zeros((4, 8))
    deployed[2:, 0] = 1.0
    deployed[:, 1] = 1.0
    q0 = np.zeros((4, 8))
    q0[1, 2] = -3e-5
    q0[2, 0] = 2e-5
    return xr.Dataset({"opening_angle": (("time", "petal"), angle),
                       "petal_deployed": (("time", "petal"), deployed),
                       "q0_deformation": (("time", "petal"), q0)},
                      coords={"time": t, "petal": list(PETALS)})


def test_one_definition_of_the_deploy_time_and_the_peaks():
    """The run summary (results.nc, the CLI) and the sweeps' metrics give the same deploy times
    (a petal that never moved has none) and peaks, from one definition (petalsim.fdst.summary)."""
    from petalsim.fdst.summary import compute_metrics, peak_time, summarize
    ds = _synthetic_run()
    summary = summarize(ds)
    metrics = compute_metrics(ds, ["deploy_time", "q0_deformation_peak"])
    expected = [0.2] + [np.nan] * 7
    np.testing.assert_array_equal(summary["deploy_times"], expected)
    np.testing.assert_array_equal(metrics["deploy_time"], expected)
    assert summary["q0_deformation"] == metrics["q0_deformation_peak"] == 3e-5
    assert summary["q0_petal"] == "A3"
    assert peak_time(ds, "q0_deformation", petal="A1") == (2e-5, 0.2)
