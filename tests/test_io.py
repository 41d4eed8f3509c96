"""Tests of petalsim.io (incremental results.nc, VTU/PVD animation), plots and progress."""
from __future__ import annotations

import io
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
import xarray as xr

from petalsim.io.netcdf import ResultsWriter, open_results
from petalsim.fdst.animation import MirrorAnimation
from petalsim.fdst.plots import write_plots
from petalsim.progress import ProgressBar, format_duration
from waits import LineReader, stop, wait_exit

SPEC = {
    "hinge_angle": (("petal",), "rad", "fold angle still to go"),
    "opening_radius": ((), "m", "opening radius"),
    "center_force": (("xyz",), "N", "force on the shaft"),
    "surface_rms": (("submirror",), "m", "surface RMS"),
    "modal": (("mode",), "1", "a dimension without coordinates"),
}
COORDS = {"petal": [f"A{k}" for k in range(1, 9)], "submirror": ["C"] + [f"A{k}" for k in range(1, 9)]}


def test_writer_round_trip_units_attrs_and_status(tmp_path):
    path = tmp_path / "results.nc"
    w = ResultsWriter(path, SPEC, attrs={"scenario": "name = \"x\"\n", "flag": True}, flush_interval=0,
                      coords=COORDS)
    ds = open_results(path)                          # readable before the first frame
    assert ds.sizes["time"] == 0 and ds.attrs["status"] == "running"
    for i in range(150):                             # past the initial capacity of 64
        w.append(0.01 * i, {"hinge_angle": np.full(8, i), "opening_radius": 0.2 + i,
                            "center_force": [i, 0, 0], "modal": [1.0, 2.0]})
    w.append(1.5, {"opening_radius": 9.0})           # missing variables are NaN there
    w.close("completed", "reached t_end = 1.5 s", attrs={"wall_time": 1.0})
    ds = xr.open_dataset(path, engine="h5netcdf")
    assert ds.sizes["time"] == 151 and list(ds.petal.values) == [f"A{k}" for k in range(1, 9)]
    assert list(ds.xyz.values) == ["x", "y", "z"] and ds.sizes["submirror"] == 9
    assert ds.time.attrs["units"] == "s" and ds.time.dtype == np.float64
    assert ds.hinge_angle.attrs == {"units": "rad", "long_name": "fold angle still to go"}
    assert ds.hinge_angle.dims == ("time", "petal") and ds.hinge_angle.values[149, 3] == 149
    assert np.isnan(ds.hinge_angle.values[150]).all() and ds.opening_radius.values[150] == 9.0
    assert np.isnan(ds.surface_rms.values).all()     # declared, never given: NaN of known shape
    assert ds.modal.shape == (151, 2)
    assert ds.attrs["status"] == "completed" and ds.attrs["stop_reason"] == "reached t_end = 1.5 s"
    assert ds.attrs["scenario"] == "name = \"x\"\n" and ds.attrs["flag"] == 1
    assert ds.attrs["n_frames"] == 151 and ds.attrs["wall_time"] == 1.0
    ds.close()
    assert not (tmp_path / "results.nc.tmp").exists()


def test_writer_rejects_unknown_names_and_wrong_shapes(tmp_path):
    w = ResultsWriter(tmp_path / "r.nc", SPEC, coords=COORDS)
    with pytest.raises(ValueError, match="unknown variable 'nope'"):
        w.append(0.0, {"nope": 1.0})
    with pytest.raises(ValueError, match=r"hinge_angle has shape \(3,\), expected \(8,\)"):
        w.append(0.0, {"hinge_angle": np.zeros(3)})
    w.close("failed", "test")


def test_writer_context_manager_records_failure(tmp_path):
    with pytest.raises(RuntimeError):
        with ResultsWriter(tmp_path / "r.nc", SPEC, coords=COORDS) as w:
            w.append(0.0, {"opening_radius": 1.0})
            raise RuntimeError("boom")
    ds = open_results(tmp_path / "r.nc")
    assert ds.attrs["status"] == "failed" and "boom" in ds.attrs["stop_reason"] and ds.sizes["time"] == 1


CHILD = textwrap.dedent("""
    import sys, numpy as np
    from petalsim.io.netcdf import ResultsWriter
    from petalsim.fdst.animation import MirrorAnimation
    out = sys.argv[1]
    spec = {"hinge_angle": (("petal",), "rad", "a"), "opening_radius": ((), "m", "r")}
    w = ResultsWriter(out + "/results.nc", spec, attrs={"scenario": "x"}, flush_interval=0, flush_frames=1)
    anim = MirrorAnimation(out, quads=[[0, 1, 2, 3]], submirror=[0])
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    i = 0
    while True:                                   # until killed
        w.append(0.001 * i, {"hinge_angle": np.full(8, float(i)), "opening_radius": float(i)})
        if i % 3 == 0:
            anim.write(0.001 * i, pts + 0.01 * i, np.full((4, 3), i), np.zeros((4, 3)))
        if i == 20:
            print("ready", flush=True)
        i += 1
""")


@pytest.mark.parametrize("delay", [0.0, 0.13, 0.41])
def test_results_readable_after_sigkill(tmp_path, delay):
    """A run killed with SIGKILL at an arbitrary moment leaves a complete results.nc and PVD."""
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(tmp_path)], stdout=subprocess.PIPE,
                            text=True)
    try:
        LineReader(proc.stdout).wait_for(lambda ln: ln.strip() == "ready", "'ready' from the child")
        if delay:
            import time
            time.sleep(delay)
        proc.kill()                                  # SIGKILL: no handler, no cleanup
        rc = wait_exit(proc)
    finally:
        stop([proc])
    assert rc == -9
    ds = xr.open_dataset(tmp_path / "results.nc", engine="h5netcdf")
    n = ds.sizes["time"]
    assert n >= 21 and ds.attrs["status"] == "running"
    np.testing.assert_array_equal(ds.opening_radius.values, np.arange(n))
    np.testing.assert_array_equal(ds.hinge_angle.values[:, 0], np.arange(n))
    ds.close()
    files = [d.get("file") for d in ET.parse(tmp_path / "mirror.pvd").getroot().iter("DataSet")]
    assert len(files) >= 7
    for f in files:
        assert meshio.read(tmp_path / f).points.shape == (4, 3)


def test_mirror_animation_readable_by_meshio(tmp_path):
    quads = np.array([[0, 1, 4, 3], [1, 2, 5, 4]])
    pts = np.array([[x, y, 0.0] for y in (0.0, 1.0) for x in (0.0, 1.0, 2.0)])
    (tmp_path / "mirror_0099.vtu").write_text("stale")          # from an earlier run: removed
    anim = MirrorAnimation(tmp_path)
    assert not (tmp_path / "mirror_0099.vtu").exists()
    with pytest.raises(ValueError, match="set_mesh"):
        anim.write(0.0, pts)
    anim.set_mesh(quads, [0, 3])
    for k in range(3):
        u = np.full((6, 3), 0.001 * k)
        anim.write(0.5 * k, pts + u, displacement=u, deformation=0.1 * u)
        root = ET.parse(anim.pvd_path).getroot()                # valid after every frame
        assert [float(d.get("timestep")) for d in root.iter("DataSet")] == [0.5 * j for j in range(k + 1)]
    anim.close()
    m = meshio.read(tmp_path / "mirror_0002.vtu")
    np.testing.assert_allclose(m.points, pts + 0.002)
    np.testing.assert_array_equal(m.cells_dict["quad"], quads)
    np.testing.assert_allclose(m.point_data["displacement"], 0.002)
    np.testing.assert_allclose(m.point_data["deformation"], 0.0002)
    np.testing.assert_array_equal(m.cell_data["submirror"][0], [0, 3])
    assert not list(tmp_path.glob("*.tmp"))


def test_plots_from_a_dataset_skip_absent_variables(tmp_path):
    t = np.linspace(0, 1, 21)
    petal = [f"A{k}" for k in range(1, 9)]
    ds = xr.Dataset({"opening_angle": (("time", "petal"), np.outer(t, np.full(8, 1.48)), {"units": "rad"}),
                     "pointing_deviation": ("time", 1e-6 * t, {"units": "rad"}),
                     "surface_rms": (("time", "submirror"), np.full((21, 9), 1e-6)),
                     "constraint_violation": ("time", 1e-12 * (1 + t)),
                     "momentum_linear": (("time", "xyz"), np.zeros((21, 3))),
                     "energy": ("time", np.full(21, np.nan))},          # no finite value: skipped
                    coords={"time": t, "petal": petal, "xyz": list("xyz"), "submirror": ["C"] + petal})
    paths = write_plots(ds, tmp_path)
    names = {p.name for p in paths}
    assert names == {"opening_angle.png", "pointing_deviation.png", "surface_rms.png",
                     "constraint_violation.png", "momentum_linear.png"}
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert write_plots(ds.isel(time=slice(0, 0)), tmp_path / "none") == []


def test_progress_bar_plain_and_tty():
    s = io.StringIO()
    bar = ProgressBar(10.0, s, tty=False, plain_interval=0.0)
    bar.update(2.5, 250)
    bar.close("done")
    lines = s.getvalue().splitlines()
    assert lines[0].startswith("t = 2.500/10 s  25.0%") and "steps/s" in lines[0] and "ETA" in lines[0]
    assert lines[-1] == "done"
    s = io.StringIO()
    bar = ProgressBar(4.0, s, tty=True, min_interval=0.0)
    bar.update(1.0, 10)
    bar.update(4.0, 40)
    bar.close()
    out = s.getvalue()
    assert "\r" in out and "t = 4.000/4 s 100.0%" in out and "steps/s" in out and out.endswith("\n")
    assert format_duration(95) == "1m35s" and format_duration(3725) == "1h02m"
    assert format_duration(float("nan")) == "?"


def test_output_folder_checks_are_one_implementation(tmp_path):
    """io.folders: a file or a missing parent is refused naming the field; a folder with files is
    refused unless forced or holding the resumable sub-folder; force removes only the named
    outputs of an earlier run."""
    from petalsim.errors import InputError
    from petalsim.io.folders import check_output_folder, prepare_output
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match=r"^--out: .* exists and is not a directory$"):
        check_output_folder(tmp_path / "file", field="--out")
    with pytest.raises(InputError, match=r"^out: the parent directory of .* does not exist$"):
        check_output_folder(tmp_path / "no" / "such")
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "results.nc").write_text("old")
    (busy / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match=r"^out: .* is not empty; choose another folder or add --force$"):
        check_output_folder(busy, hint="add --force")
    with pytest.raises(InputError, match="holds no earlier runs/"):
        check_output_folder(busy, resumable="runs")
    (busy / "runs").mkdir()
    assert check_output_folder(busy, resumable="runs") == busy
    assert prepare_output(busy, ("results.nc", "runs"), force=True) == busy
    assert sorted(p.name for p in busy.iterdir()) == ["notes.txt"]
    fresh = prepare_output(tmp_path / "fresh", ("results.nc",))
    assert fresh.is_dir() and not any(fresh.iterdir())
