"""``petalsim`` CLI on a REAL short run (the telescope model integrated, no fake core).

The run: petal A1 of the free-floating telescope opens by a cycloidal servo over a small fold
angle (2 deg in 60 ms, so that it deploys inside the 80 ms simulated), on a coarse mesh (4 x 1
elements per sub-mirror, 3 x 3 Gauss points), dt 4 ms, an output every 2 steps and a VTU frame
every 2 outputs: 20 time steps, a few seconds. It is run once (module fixture) through
``main(["run", FILE, "--out", DIR])``; the checks read what it printed and wrote. No check
depends on the wall-clock time: the printed wall time is only compared with the one stored in
results.nc.
"""
from __future__ import annotations

import contextlib
import io
import math
import re
import shutil
import subprocess
import sys
import types
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

import petalsim as ps
from petalsim.cli import main
from waits import STARTUP

FOLD = math.radians(2.0)          # fold angle of A1 [rad]
DURATION = 0.06                   # cycloidal servo time [s]
T_END, DT, EVERY, VTU_EVERY = 0.08, 0.004, 2, 2
MESH = dict(center_n=4, center_n_radial=1, petal_n_circ=4, petal_n_radial=1)
SCENARIO = f"""name = "real-short-run"
description = "A1 opens 2 deg by servo on the free-floating telescope, coarse mesh"
support = "free-floating"
[petals.A1]
drive = "servo"
fold_angle = "{FOLD!r} rad"
[servo]
law = "cycloidal"
duration = {DURATION}
[mesh]
{chr(10).join(f"{k} = {v}" for k, v in MESH.items())}
center_grading = 1.0
petal_grading = 1.0
quadrature = 3
[simulation]
t_end = {T_END}
dt = {DT}
reproducible = true
[output]
every = {EVERY}
vtu_every = {VTU_EVERY}
plots = true
"""
DEPLOYED_TOLERANCE = math.radians(0.01)   # petalsim's "deployed" band (fdst.metrics, 0.01 deg)


def cycloidal_opening(t):
    """Opening angle [rad] of the cycloidal servo law (the reference of the prescribed hinge)."""
    s = np.clip(np.asarray(t) / DURATION, 0.0, 1.0)
    return FOLD * (s - np.sin(2.0 * np.pi * s) / (2.0 * np.pi))


def run_cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("real_run")
    scenario = d / "scenario.toml"
    scenario.write_text(SCENARIO)
    out = d / "out"
    rc, stdout, stderr = run_cli("run", scenario, "--out", out)
    ds = ps.open_results(out / "results.nc") if (out / "results.nc").exists() else None
    return types.SimpleNamespace(dir=d, scenario=scenario, out=out, rc=rc, stdout=stdout,
                                 stderr=stderr, ds=ds)


def _summary(stdout):
    """The end-of-run block: the status line and the indented lines after it."""
    lines = stdout.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("petalsim: completed"))
    return lines[i], [ln.strip() for ln in lines[i + 1:] if ln.startswith("  ")]


def _seconds(text):
    """A duration as petalsim.progress.format_duration prints it ('4.2s', '35s', '1m35s', '1h02m')."""
    m = re.fullmatch(r"(?:(\d+)h)?(?:(\d+)m)?(?:([\d.]+)s)?", text)
    assert m and text, text
    h, mi, s = (float(g) if g else 0.0 for g in m.groups())
    return 3600 * h + 60 * mi + s


def test_version_in_a_subprocess():
    proc = subprocess.run([sys.executable, "-m", "petalsim", "--version"], capture_output=True, text=True,
                          timeout=STARTUP)
    assert proc.returncode == 0, proc.stderr
    assert ps.__version__ in proc.stdout
    assert proc.stdout == f"petalsim {ps.__version__}\n"


def test_real_run_writes_results_scenario_plots_and_animation(real_run):
    assert real_run.rc == 0, real_run.stderr
    out, ds = real_run.out, real_run.ds
    assert sorted(p.name for p in out.iterdir()) == ["plots", "results.nc", "scenario.toml", "vtu"]
    # results.nc: the whole run, every output step
    assert ds.attrs["status"] == "completed" and ds.attrs["scenario_name"] == "real-short-run"
    n_out = round(T_END / DT) // EVERY + 1
    np.testing.assert_allclose(ds.time.values, np.arange(n_out) * EVERY * DT, rtol=0, atol=1e-12)
    # scenario.toml: the complete scenario, reading back to the one that was run
    assert ps.load_scenario(out / "scenario.toml") == ps.load_scenario(real_run.scenario)
    assert ds.attrs["scenario"] == (out / "scenario.toml").read_text()
    # plots/*.png: real PNG files, one per quantity group
    pngs = {p.name: p.read_bytes() for p in (out / "plots").glob("*.png")}
    assert {"opening_angle.png", "pointing_deviation.png", "q0_deformation.png", "surface_rms.png",
            "satellite_displacement.png"} <= set(pngs)
    for name, data in pngs.items():
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 2000, name
    # vtu/mirror.pvd: a frame every VTU_EVERY outputs, at the results' times
    sets = list(ET.parse(out / "vtu" / "mirror.pvd").getroot().iter("DataSet"))
    times = [float(s.get("timestep")) for s in sets]
    np.testing.assert_allclose(times, ds.time.values[::VTU_EVERY], rtol=1e-12, atol=0)
    files = [s.get("file") for s in sets]
    assert sorted(files) == sorted(p.name for p in (out / "vtu").glob("mirror_*.vtu"))
    n_quads = 8 * MESH["center_n"] * MESH["center_n_radial"] + 8 * MESH["petal_n_circ"] * MESH["petal_n_radial"]
    n_points = 8 * MESH["center_n"] * (MESH["center_n_radial"] + 1) \
        + 8 * (MESH["petal_n_circ"] + 1) * (MESH["petal_n_radial"] + 1)
    first, last = (meshio.read(out / "vtu" / f) for f in (files[0], files[-1]))
    for m in (first, last):
        assert m.cells_dict["quad"].shape == (n_quads, 4) and m.points.shape == (n_points, 3)
        np.testing.assert_array_equal(np.bincount(m.cell_data["submirror"][0], minlength=9),
                                      [n_quads // 2] + [n_quads // 16] * 8)
    # the folded start is stress free and at rest; by the end the mirror has moved
    assert np.abs(first.point_data["displacement"]).max() < 1e-12
    assert np.abs(first.point_data["deformation"]).max() < 1e-12
    assert np.abs(last.point_data["displacement"]).max() > 1e-4


def test_the_petal_follows_the_servo_law(real_run):
    ds = real_run.ds
    t = ds.time.values
    opening = ds.opening_angle.sel(petal="A1").values
    np.testing.assert_allclose(opening, cycloidal_opening(t), rtol=0, atol=1e-9)
    np.testing.assert_allclose(ds.opening_angle.values[:, 1:], 0.0, rtol=0, atol=1e-12)
    deployed = ds.petal_deployed.sel(petal="A1").values > 0.5
    np.testing.assert_array_equal(deployed, FOLD - cycloidal_opening(t) <= DEPLOYED_TOLERANCE)


def test_newton_iterations_are_counted_for_every_step(real_run):
    ds = real_run.ds
    it = ds.newton_iterations.values
    n_steps = int(ds.attrs["n_steps"])
    assert it[0] == 0                                        # the start: no step yet
    assert np.all(it[1:] >= 1) and np.all(it == np.round(it))   # >= 1 iteration for each step
    assert it.sum() > 0
    assert n_steps >= round(T_END / DT)                      # step cuts only add steps
    assert int(ds.attrs["n_newton"]) >= n_steps              # every step iterated at least once
    assert it[1:].sum() <= int(ds.attrs["n_newton"])         # the output steps are among them


def test_end_of_run_summary(real_run):
    ds, a = real_run.ds, real_run.ds.attrs
    status, lines = _summary(real_run.stdout)
    assert real_run.stdout.splitlines()[0].startswith("petalsim run: real-short-run: A1 by servo, free-floating")
    m = re.fullmatch(r"petalsim: completed: reached t_end = ([\d.]+) s \(t = ([\d.]+) s of ([\d.]+) s, "
                     r"(\d+) steps, (\S+) wall\)", status)
    assert m, status
    assert float(m[1]) == float(m[2]) == float(m[3]) == pytest.approx(T_END, rel=1e-12)
    assert int(m[4]) == int(a["n_steps"])
    wall = float(a["wall_time"])                             # the printed wall time is the stored one
    assert _seconds(m[5]) == pytest.approx(wall, abs=0.05 if wall < 10 else 0.5 if wall < 3600 else 30)
    labels = [re.sub(r"[-\d.e+]+ (arcsec|mm|um|s)", "#", ln) for ln in lines]
    assert labels == ["peak pointing deviation #",
                      "peak Q0 deformation # (A1), peak JQ0 deformation # (A1)",
                      "peak surface RMS # (A1)",
                      "deployed: A1 #",
                      labels[-1]]
    assert lines[-1].startswith("files: ") and "(6 frames)" in lines[-1]

    def shown(line, label):
        mm = re.search(rf"{label} ([-\d.e+]+) (arcsec|mm|um)", line)
        return float(mm[1]) * {"arcsec": 1.0, "mm": 1e-3, "um": 1e-6}[mm[2]]

    # each figure against results.nc (4 significant digits printed: rel. 1e-3)
    pointing = np.degrees(np.abs(ds.pointing_deviation.values).max()) * 3600.0
    assert pointing > 1.0                                    # the free-floating base tilts
    assert shown(lines[0], "deviation") == pytest.approx(pointing, rel=1e-3)
    assert shown(lines[1], "Q0 deformation") == pytest.approx(np.abs(ds.q0_deformation.values).max(), rel=1e-3)
    assert shown(lines[1], "JQ0 deformation") == pytest.approx(np.abs(ds.jq0_deformation.values).max(), rel=1e-3)
    assert shown(lines[2], "RMS") == pytest.approx(np.nanmax(ds.surface_rms.values), rel=1e-3)
    # deploy time: the first output at which the servo law is within 0.01 deg of the stop
    t = ds.time.values
    t_dep = t[np.argmax(FOLD - cycloidal_opening(t) <= DEPLOYED_TOLERANCE)]
    assert DURATION - EVERY * DT < t_dep <= DURATION + EVERY * DT
    assert lines[3] == f"deployed: A1 {t_dep:.3g} s"
    assert float(a["summary_deploy_times"][0]) == pytest.approx(t_dep, abs=1e-12)


def test_rerun_into_the_same_folder_needs_force(real_run, tmp_path):
    # a copy of the finished run's folder, so that the other checks keep the original
    out = tmp_path / "out"
    shutil.copytree(real_run.out, out)
    results = out / "results.nc"
    before, mtime = results.read_bytes(), results.stat().st_mtime_ns
    listing = sorted(p.relative_to(out) for p in out.rglob("*"))
    rc, stdout, stderr = run_cli("run", real_run.scenario, "--out", out)
    assert rc == 2 and stdout == ""
    assert len(stderr.splitlines()) == 1 and "--force" in stderr and str(out) in stderr
    assert results.read_bytes() == before and results.stat().st_mtime_ns == mtime
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == listing
    # with --force the run replaces them: the same results, bit for bit (simulation.reproducible:
    # with the Newton reuse timed, the machine's load moved a step cut on this coarse mesh and
    # a rerun differed by 0.1% of Q0)
    rc, stdout, stderr = run_cli("run", real_run.scenario, "--out", out, "--force")
    assert rc == 0, stderr
    assert _summary(stdout)[0].startswith("petalsim: completed: reached t_end = 0.08 s")
    again = ps.open_results(results)
    assert again.attrs["status"] == "completed"
    for name in ("opening_angle", "q0_deformation", "pointing_deviation", "surface_rms"):
        np.testing.assert_array_equal(again[name].values, real_run.ds[name].values, err_msg=name)
    assert len(list((out / "vtu").glob("mirror_*.vtu"))) == 6


def test_all_petals_held_warns_that_nothing_deploys(tmp_path):
    f = tmp_path / "hold.toml"
    f.write_text('name = "all-held"\n[mesh]\n' + "\n".join(f"{k} = {v}" for k, v in MESH.items())
                 + "\nquadrature = 3\n[simulation]\nt_end = 0.008\ndt = 0.004\n"
                   "[output]\nevery = 1\nvtu_every = 0\nplots = false\n")
    rc, stdout, stderr = run_cli("run", f, "--out", tmp_path / "out")
    assert rc == 0, stderr
    warning = [ln for ln in stderr.splitlines() if "warning" in ln]
    assert len(warning) == 1 and "no petal deploys" in warning[0] and "'all-held'" in warning[0]
    status, lines = _summary(stdout)
    assert "deployed: none" in lines
    ds = ps.open_results(tmp_path / "out" / "results.nc")
    assert ds.sizes["time"] == 3
    np.testing.assert_allclose(ds.opening_angle.values, 0.0, rtol=0, atol=1e-12)   # held folded
    np.testing.assert_allclose(ds.hinge_angle.values, math.radians(85.0), rtol=1e-12)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["results.nc", "scenario.toml"]
