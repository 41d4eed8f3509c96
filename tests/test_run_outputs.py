"""The outputs of a deployed run that are not time series: the surface error maps in results.nc
(``surface_error_map`` over ``map_time``), the summary's aperture and frequency lines, and
``vtu/modes.vtu``, each checked against a computation of its own.

The run: all eight petals open by a cycloidal servo in 40 ms, A1 over 6 deg, A2 over 4 deg, the
others over 2 deg (no mirror symmetry left: a map transposed or mirrored differs), on the center-fixed
telescope (the hub is the ground, so the ideal mirror's frame is the world frame), a coarse mesh
(4 x 1 elements per sub-mirror, 3 x 3 Gauss points), dt 4 ms to 80 ms, an output every step and
a VTU frame every 5 outputs (20 ms), surface maps at 60 and 80 ms on a 64-pixel pupil, modes every
40 ms. The petals are deployed from 32 ms on and ring after the servo stops, so the maps at 60 and
80 ms differ (their RMS by a factor of two and a half). It is run once through ``petalsim run FILE --out
DIR``; the mode shapes of that run's modal analyses are kept by a wrapper around the run's core.
"""
from __future__ import annotations

import contextlib
import io
import math
import re
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

import petalsim as ps
import petalsim.fdst.run as fdst_run
from petalsim.cli import main

FOLD = {"A1": math.radians(6.0), "A2": math.radians(4.0)}    # fold angles [rad], the others 2 deg
T_END, DT, VTU_EVERY = 0.08, 0.004, 5
MAP_TIMES = (0.06, 0.08)                 # [s], on VTU frames
MESH = dict(center_n=4, center_n_radial=1, petal_n_circ=4, petal_n_radial=1, center_grading=1.0,
            petal_grading=1.0, quadrature=3)
ARCSEC = math.degrees(1.0) * 3600.0      # arcsec per rad


def scenario():
    return ps.get_preset("all-petals").updated({
        "name": "deployed-outputs", "support": "center-fixed", "mesh": MESH,
        "petals": {f"A{k}": {"drive": "servo", "fold_angle": FOLD.get(f"A{k}", math.radians(2.0))}
                   for k in range(1, 9)},
        "servo": {"law": "cycloidal", "duration": 0.04},
        "simulation": {"t_end": T_END, "dt": DT, "reproducible": True},
        "output": {"every": 1, "vtu_every": VTU_EVERY, "plots": False},
        "optics": {"map_times": list(MAP_TIMES), "pupil_samples": 64},
        "modes": {"every": 0.04, "count": 4}})


@pytest.fixture(scope="module")
def deployed_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("deployed_run")
    sc = scenario()
    sc.save(d / "scenario.toml")
    core, modal_states = fdst_run.run_scenario, []

    def keep_modes(*args, on_output, **kwargs):
        def record(frame):
            if frame.modes is not None:
                modal_states.append((frame.modes, np.asarray(frame.values["petal_deployed"])))
            on_output(frame)
        return core(*args, on_output=record, **kwargs)

    out, err = io.StringIO(), io.StringIO()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(fdst_run, "run_scenario", keep_modes)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = main(["run", str(d / "scenario.toml"), "--out", str(d / "out")])
    assert rc == 0, err.getvalue()
    ds = ps.open_results(d / "out" / "results.nc")
    assert ds.attrs["status"] == "completed"
    return sc, d / "out", ds, out.getvalue(), modal_states


def _summary_lines(stdout):
    lines = stdout.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("petalsim: completed"))
    return [ln.strip() for ln in lines[i + 1:] if ln.startswith("  ")]


def _line(stdout, start):
    found = [ln for ln in _summary_lines(stdout) if ln.startswith(start)]
    assert len(found) == 1, _summary_lines(stdout)
    return found[0]


def _length(number, unit):
    """A printed length [m]: nm, um or mm."""
    return float(number) * {"nm": 1e-9, "um": 1e-6, "mm": 1e-3}[unit]


def _frame_at(out, t):
    sets = list(ET.parse(out / "vtu" / "mirror.pvd").getroot().iter("DataSet"))
    k = int(np.argmin([abs(float(s.get("timestep")) - t) for s in sets]))
    assert abs(float(sets[k].get("timestep")) - t) < 1e-12
    return meshio.read(out / "vtu" / sets[k].get("file"))


def _normal_error(points, focal_length):
    """Distance of points (n, 3) [m] from the paraboloid z = r^2 / 4f along its normal."""
    r2 = points[:, 0] ** 2 + points[:, 1] ** 2
    return (points[:, 2] - r2 / (4.0 * focal_length)) / np.sqrt(1.0 + r2 / (4.0 * focal_length ** 2))


# ---- surface_error_map / map_times -------------------------------------------------------------
def test_surface_maps_at_the_map_times_on_the_pupil_grid(deployed_run):
    sc, _, ds, _, _ = deployed_run
    smap = ds["surface_error_map"]
    n, radius = sc.optics.pupil_samples, sc.geometry.aperture_radius
    assert smap.dims == ("map_time", "pupil_y", "pupil_x") and smap.shape == (2, n, n)
    assert smap.attrs["units"] == "m"
    np.testing.assert_allclose(ds["map_time"].values, MAP_TIMES, rtol=0, atol=1e-12)
    centres = -radius + (np.arange(n) + 0.5) * 2.0 * radius / n       # pixel centres [m]
    np.testing.assert_allclose(ds["pupil_x"].values, centres, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ds["pupil_y"].values, centres, rtol=0, atol=1e-15)
    X, Y = np.meshgrid(centres, centres)
    r = np.hypot(X, Y)
    for m in smap.values:
        inside = np.isfinite(m)
        assert not inside[r > radius].any() and not inside[r < sc.geometry.hub_radius].any()
        ring = (r <= radius) & (r >= sc.geometry.hub_radius)
        assert inside.sum() > 0.95 * ring.sum()          # the gaps between the shells are thin


def _nodal_map(mesh, X, Y, focal_length):
    """The nodes' normal errors interpolated linearly on the pixels ``(X, Y)`` over each
    sub-mirror's quadrilaterals (two triangles each), NaN outside the shells."""
    from matplotlib.tri import LinearTriInterpolator, Triangulation
    error = _normal_error(mesh.points, focal_length)
    quads, owner = mesh.cells_dict["quad"], mesh.cell_data["submirror"][0]
    out = np.full(X.shape, np.nan)
    for part in np.unique(owner):
        nodes, corners = np.unique(quads[owner == part], return_inverse=True)
        corners = corners.reshape(-1, 4)
        tri = Triangulation(*mesh.points[nodes, :2].T, np.vstack([corners[:, [0, 1, 2]], corners[:, [0, 2, 3]]]))
        values = np.ma.filled(LinearTriInterpolator(tri, error[nodes])(X, Y), np.nan)
        out = np.where(np.isnan(out), values, out)
    return out


def test_surface_maps_are_the_normal_error_of_the_run_s_own_nodes(deployed_run):
    """From the VTU frame at each map time (the run's own coordinates; the hub is the ground, so
    the world frame is the ideal mirror's), the nodes' distance from the ideal paraboloid along
    its normal, computed here: at the nodes the map interpolates to it within 8% of its peak
    (found: 2.5%), and over the pixels the nodes' linear interpolation differs from the map by
    less than 25% RMS (found: 13%; the map interpolates the errors at the Gauss points, which see
    the shells' bending between the nodes). A map transposed, mirrored, of the other time or of
    the other sign fails one of them."""
    sc, out, ds, _, _ = deployed_run
    f = sc.geometry.focal_length
    x = ds["pupil_x"].values
    X, Y = np.meshgrid(x, ds["pupil_y"].values)
    for k, t in enumerate(MAP_TIMES):
        mesh = _frame_at(out, t)
        smap = ds["surface_error_map"].values[k]
        expected = _normal_error(mesh.points, f)
        at_nodes = RegularGridInterpolator((x, x), smap, bounds_error=False,
                                           fill_value=np.nan)(mesh.points[:, [1, 0]])
        ok = np.isfinite(at_nodes)
        assert ok.sum() >= 0.4 * len(expected)           # those inside the pupil's pixel centres
        np.testing.assert_allclose(at_nodes[ok], expected[ok], rtol=0, atol=0.08 * np.abs(expected).max())
        nodal = _nodal_map(mesh, X, Y, f)
        both = np.isfinite(nodal) & np.isfinite(smap)
        assert both.sum() >= 0.95 * np.isfinite(smap).sum()
        rms = np.sqrt(np.mean(nodal[both] ** 2))
        assert np.sqrt(np.mean((smap[both] - nodal[both]) ** 2)) < 0.25 * rms, t


def test_surface_maps_agree_with_the_time_series_at_their_time(deployed_run):
    """The map's pixel RMS against ``surface_rms_total`` and, with the on-axis OPD 2 e_n cos(alpha)
    (tan alpha = r / 2f) and a least-squares plane removed on the pixels, against ``wavefront_rms`` (both integrated
    at the Gauss points): 5% (found: 1.5%)."""
    sc, _, ds, _, _ = deployed_run
    f = sc.geometry.focal_length
    X, Y = np.meshgrid(ds["pupil_x"].values, ds["pupil_y"].values)
    for k, t in enumerate(MAP_TIMES):
        i = int(np.argmin(np.abs(ds["time"].values - t)))
        m = ds["surface_error_map"].values[k]
        ok = np.isfinite(m)
        assert float(np.sqrt(np.mean(m[ok] ** 2))) == pytest.approx(float(ds["surface_rms_total"][i]), rel=0.05)
        w = 2.0 * m[ok] / np.sqrt(1.0 + (X[ok] ** 2 + Y[ok] ** 2) / (4.0 * f ** 2))    # on-axis OPD
        G = np.column_stack([np.ones(ok.sum()), X[ok], Y[ok]])
        residual = w - G @ np.linalg.lstsq(G, w, rcond=None)[0]
        assert float(np.sqrt(np.mean(residual ** 2))) == pytest.approx(float(ds["wavefront_rms"][i]), rel=0.05)


# ---- the summary's aperture and frequency lines ------------------------------------------------
def test_summary_aperture_lines_are_the_results(deployed_run):
    """Printed with 4 significant digits (the Strehl ratio 3): rel. 1e-3 against results.nc;
    the Strehl ratio also against the extended Marechal estimate of the final wavefront."""
    sc, _, ds, stdout, _ = deployed_run
    line = _line(stdout, "deployed aperture:")
    m = re.fullmatch(r"deployed aperture: wavefront RMS \(piston/tip/tilt removed\) peak ([\d.e+-]+) (nm|um|mm), "
                     r"final ([\d.e+-]+) (nm|um|mm); Strehl at the end ([\d.e+-]+)", line)
    assert m, line
    w = ds["wavefront_rms"].values
    deployed = np.isfinite(w)
    assert deployed.sum() >= 10 and not deployed[0]
    assert _length(m[1], m[2]) == pytest.approx(w[deployed].max(), rel=1e-3)
    assert _length(m[3], m[4]) == pytest.approx(w[deployed][-1], rel=1e-3)
    strehl = float(ds["strehl"].values[deployed][-1])
    assert float(m[5]) == pytest.approx(strehl, rel=5e-3, abs=1e-300)
    marechal = math.exp(-(2.0 * math.pi * w[deployed][-1] / sc.optics.wavelength) ** 2)
    assert strehl == pytest.approx(marechal, rel=1e-9, abs=1e-300)

    line = _line(stdout, "petal co-phasing errors")
    m = re.fullmatch(r"petal co-phasing errors \(peak\): piston ([\d.e+-]+) (nm|um|mm), "
                     r"tip ([\d.e+-]+) arcsec, tilt ([\d.e+-]+) arcsec", line)
    assert m, line

    def peak(name):
        return float(np.abs(ds[name].values[deployed]).max())
    assert peak("segment_piston") > 1e-6                 # the petals ring: a real figure
    assert _length(m[1], m[2]) == pytest.approx(peak("segment_piston"), rel=1e-3)
    assert float(m[3]) == pytest.approx(peak("segment_tip") * ARCSEC, rel=1e-3)
    assert float(m[4]) == pytest.approx(peak("segment_tilt") * ARCSEC, rel=1e-3)


def test_summary_frequency_line_is_the_last_modal_analysis(deployed_run, tmp_path):
    """The lowest frequency of the last analysis (center-fixed: no rigid-body modes) as results.nc
    holds it, printed with 4 significant digits (those of the folded start's analysis differ in
    the last), and against ``petalsim modes --deployed`` (the stress-free mirror at
    rest, while the run's petals ring at 80 ms): 0.2% (found: 0.02%)."""
    sc, out, ds, stdout, _ = deployed_run
    line = _line(stdout, "lowest elastic frequency")
    m = re.fullmatch(r"lowest elastic frequency ([\d.]+) Hz \(modes at t = ([\d.]+) s\)", line)
    assert m, line
    np.testing.assert_allclose(ds["time_modes"].values, [0.0, 0.04, 0.08], rtol=0, atol=1e-12)
    assert float(m[2]) == pytest.approx(T_END, rel=1e-12)
    lowest = float(ds["frequency"].values[-1].min())
    assert m[1] == f"{lowest:.4g}"
    modes_out = tmp_path / "modes"
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["modes", str(out / "scenario.toml"), "--deployed", "--count", "4",
                     "--out", str(modes_out)]) == 0
    at_rest = ps.open_results(modes_out / "modes.nc")["frequency"].values
    assert float(m[1]) == pytest.approx(float(at_rest.min()), rel=2e-3)


# ---- vtu/modes.vtu -----------------------------------------------------------------------------
def test_modes_vtu_holds_the_deployed_mode_shapes(deployed_run):
    """One point-data vector per mode, named by its number and frequency; each is the mode shape
    the run's last analysis with every petal deployed returned at the shell nodes, scaled to a
    largest nodal displacement of 1 (the sign is arbitrary); the points are the nodes at that
    state; the cells are the animation's."""
    sc, out, ds, _, modal_states = deployed_run
    assert len(modal_states) == 3
    deployed = [st for st, petal_deployed in modal_states if np.all(petal_deployed > 0.5)]
    assert [st.time for st in deployed] == pytest.approx([0.04, 0.08], abs=1e-12)
    st = deployed[-1]
    vtu = meshio.read(out / "vtu" / "modes.vtu")
    names = list(vtu.point_data)
    assert len(names) == sc.modes.count == len(st.frequency)
    for k, name in enumerate(names):
        mm = re.fullmatch(r"mode_(\d\d)_([\d.]+)Hz", name)
        assert mm and int(mm[1]) == k + 1, name
        assert float(mm[2]) == pytest.approx(float(ds["frequency"].values[-1, k]), rel=5e-4)
    np.testing.assert_allclose(vtu.points, st.points, rtol=0, atol=1e-12)
    first = _frame_at(out, 0.0)
    np.testing.assert_array_equal(vtu.cells_dict["quad"], first.cells_dict["quad"])
    np.testing.assert_array_equal(vtu.cell_data["submirror"][0], first.cell_data["submirror"][0])
    for name, phi in zip(names, st.node_shapes):
        got = vtu.point_data[name]
        assert got.shape == phi.shape == (len(st.points), 3)
        assert np.linalg.norm(got, axis=1).max() == pytest.approx(1.0, rel=1e-12)
        expected = phi / np.linalg.norm(phi, axis=1).max()
        sign = 1.0 if np.abs(got - expected).max() <= np.abs(got + expected).max() else -1.0
        np.testing.assert_allclose(got, sign * expected, rtol=0, atol=1e-12, err_msg=name)
