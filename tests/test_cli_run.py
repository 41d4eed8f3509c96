"""Tests of ``petalsim run / presets / schema`` with a fake simulation core.

The fake stands in for ``petalsim.fdst.run.run_scenario`` and the ``VARIABLES`` it writes
(the contract: ``run_scenario(scenario, *, on_output, should_stop, newton) -> RunSummary``; frames
with ``time``, ``values``, ``surface`` and, on the first frame, ``mesh_cells``), so these tests
check the run-and-write layer and the CLI's wiring (validation, files, exit codes, Ctrl-C) without
running the telescope model (tests/test_cli_real.py runs it).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import types
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest
import xarray as xr

from petalsim import cli
from petalsim.fdst.presets import PRESETS
from petalsim.fdst.scenario import load_scenario
from waits import LineReader, stop, wait_exit, wait_until

FAKE_BACKEND = textwrap.dedent('''
    import os, signal, time
    import numpy as np

    VARIABLES = {
        "hinge_angle": (("petal",), "rad", "fold angle still to go"),
        "opening_rate": (("petal",), "rad s-1", "rate"),
        "opening_radius": ((), "m", "opening radius"),
        "pointing_deviation": ((), "rad", "pointing deviation"),
        "satellite_displacement": (("xyz",), "m", "satellite displacement"),
        "surface_rms": (("submirror",), "m", "surface RMS"),
    }
    BEHAVIOUR = {"mode": "complete", "after": 3, "sleep": 0.0}

    from petalsim.fdst.stream import Frame, RunSummary

    QUADS = np.array([[0, 1, 4, 3], [1, 2, 5, 4]])
    PTS = np.array([[x, y, 0.0] for y in (0.0, 0.1) for x in (0.0, 0.1, 0.2)])

    def run_scenario(scenario, *, on_output, should_stop, newton=None, model=None):
        sim, out = scenario.simulation, scenario.output
        n = int(round(sim.t_end / sim.dt))
        k = 0
        for step in range(0, n + 1):
            if should_stop():
                return RunSummary("interrupted", f"stopped at t = {step * sim.dt:g} s", step, 0.0)
            if step % out.every:
                continue
            t = step * sim.dt
            th = np.full(8, 1.48 * (1 - t / sim.t_end))
            values = {"hinge_angle": th, "opening_rate": np.full(8, 1.48 / sim.t_end),
                      "opening_radius": 0.2 + 0.3 * t / sim.t_end, "pointing_deviation": 1e-6 * t,
                      "satellite_displacement": [0.0, 0.0, -1e-4 * t], "surface_rms": np.full(9, 1e-7)}
            vtu = out.vtu_every and k % out.vtu_every == 0
            u = np.full((6, 3), 1e-3 * t)
            on_output(Frame(t, step, values, (PTS + u, u, 0.1 * u) if vtu else None,
                            (QUADS, np.array([0, 1])) if k == 0 else None))
            k += 1
            if BEHAVIOUR["mode"] == "raise" and k == BEHAVIOUR["after"]:
                raise RuntimeError("solver blew up")
            if BEHAVIOUR["mode"] == "fail" and k == BEHAVIOUR["after"]:
                return RunSummary("failed", f"Newton did not converge at t = {t:g} s", step, 0.0)
            if BEHAVIOUR["mode"] == "sigint" and k == BEHAVIOUR["after"]:
                os.kill(os.getpid(), signal.SIGINT)
            time.sleep(BEHAVIOUR["sleep"])
        return RunSummary("completed", f"reached t_end = {sim.t_end:g} s", n, 0.0)
''')


@pytest.fixture
def backend(monkeypatch):
    """Install the fake core as petalsim.fdst.run.run_scenario and its variables as the
    VARIABLES the run writes."""
    import petalsim.fdst.run as run_mod
    mod = types.ModuleType("fake_core")
    monkeypatch.setitem(sys.modules, "fake_core", mod)
    exec(FAKE_BACKEND, mod.__dict__)
    monkeypatch.setattr(run_mod, "run_scenario", mod.run_scenario)
    monkeypatch.setattr(run_mod, "VARIABLES", mod.VARIABLES)
    monkeypatch.setattr(run_mod, "build_checked", lambda sc: None)      # the fake core needs no model
    return mod


def _status_line(stdout: str) -> str:
    return next(ln for ln in stdout.splitlines() if ln.startswith("petalsim: ") and ":" in ln[10:])


def run(*argv):
    return cli.main(["run", *map(str, argv)])


def test_run_writes_results_plots_animation_and_scenario(backend, tmp_path, capsys):
    out, saved = tmp_path / "out", tmp_path / "saved.toml"
    rc = run("--preset", "servo", "--out", out, "--t-end", 0.2, "--save-scenario", saved)
    text = capsys.readouterr().out
    assert rc == 0
    assert _status_line(text).startswith("petalsim: completed: reached t_end = 0.2 s")
    files = text.strip().splitlines()[-1]
    assert str(out / "results.nc") in files and str(out / "vtu" / "mirror.pvd") in files
    ds = xr.open_dataset(out / "results.nc", engine="h5netcdf")
    assert ds.attrs["status"] == "completed" and ds.sizes["time"] == 21
    assert ds.hinge_angle.attrs["units"] == "rad" and list(ds.petal.values)[0] == "A1"
    sc = load_scenario(saved)                               # the run reads back to the same run
    assert sc == PRESETS["servo"].scenario().updated({"simulation": {"t_end": 0.2}})
    assert ds.attrs["scenario"] == saved.read_text() and ds.attrs["scenario_name"] == "servo"
    ds.close()
    assert (out / "scenario.toml").read_text() == saved.read_text()
    pngs = {p.name for p in (out / "plots").glob("*.png")}
    assert {"opening_rate.png", "opening_radius.png", "pointing_deviation.png",
            "satellite_displacement.png", "surface_rms.png"} == pngs
    assert sorted(p.name for p in out.iterdir()) == ["plots", "results.nc", "scenario.toml", "vtu"]
    files = [d.get("file") for d in ET.parse(out / "vtu" / "mirror.pvd").getroot().iter("DataSet")]
    assert len(files) == 5                                   # 21 outputs, a VTU every 5th
    m = meshio.read(out / "vtu" / files[-1])
    assert m.cells_dict["quad"].shape == (2, 4) and m.point_data["displacement"].shape == (6, 3)
    np.testing.assert_array_equal(m.cell_data["submirror"][0], [0, 1])


def test_run_from_a_scenario_file(backend, tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text('name = "mine"\n[petals.A3]\ndrive = "servo"\n[simulation]\nt_end = "50 ms"\n'
                 "dt = 0.01\n[output]\nevery = 1\nvtu_every = 0\nplots = false\n")
    assert run(f, "--out", tmp_path / "o") == 0
    out = tmp_path / "o"
    assert sorted(p.name for p in out.iterdir()) == ["results.nc", "scenario.toml"]
    ds = xr.open_dataset(out / "results.nc", engine="h5netcdf")
    assert ds.sizes["time"] == 6 and ds.attrs["scenario_name"] == "mine"
    ds.close()


def test_failed_run_keeps_what_was_computed(backend, tmp_path, capsys):
    backend.BEHAVIOUR.update(mode="raise", after=4)
    out = tmp_path / "o"
    assert run("--preset", "servo", "--out", out, "--t-end", 0.2) == 1
    text = capsys.readouterr().out
    assert _status_line(text).startswith("petalsim: failed: RuntimeError: solver blew up")
    assert "traceback" in text.strip().splitlines()[-1]
    ds = xr.open_dataset(out / "results.nc", engine="h5netcdf")
    assert ds.attrs["status"] == "failed" and "solver blew up" in ds.attrs["stop_reason"]
    assert ds.sizes["time"] == 4
    ds.close()
    assert (out / "plots" / "opening_rate.png").exists() and "RuntimeError" in (out / "traceback.txt").read_text()

    backend.BEHAVIOUR.update(mode="fail", after=2)
    assert run("--preset", "servo", "--out", out, "--t-end", 0.2) == 2        # not empty: refused
    assert "--force" in capsys.readouterr().err
    assert run("--preset", "servo", "--out", out, "--t-end", 0.2, "--force") == 1
    ds = xr.open_dataset(out / "results.nc", engine="h5netcdf")
    assert ds.attrs["status"] == "failed" and ds.attrs["stop_reason"].startswith("Newton did not converge")
    ds.close()
    assert not (out / "traceback.txt").exists()


def test_ctrl_c_stops_cleanly(backend, tmp_path, capsys):
    backend.BEHAVIOUR.update(mode="sigint", after=3)
    out = tmp_path / "o"
    before = signal.getsignal(signal.SIGINT)      # default, or SIG_IGN in a background job
    assert run("--preset", "servo", "--out", out, "--t-end", 0.2) == 130
    assert _status_line(capsys.readouterr().out).startswith("petalsim: interrupted: stopped")
    ds = xr.open_dataset(out / "results.nc", engine="h5netcdf")
    assert ds.attrs["status"] == "interrupted" and ds.sizes["time"] == 3
    ds.close()
    assert signal.getsignal(signal.SIGINT) is before                         # handler restored


def test_ctrl_c_in_a_real_process(tmp_path):
    """SIGINT sent to a running ``petalsim run`` ends it with status interrupted and exit 130."""
    script = tmp_path / "child.py"
    script.write_text(textwrap.dedent(f'''
        import sys, types
        import petalsim.fdst.run as run_mod
        mod = types.ModuleType("fake_core")
        sys.modules["fake_core"] = mod
        exec({FAKE_BACKEND!r}, mod.__dict__)
        mod.BEHAVIOUR["sleep"] = 0.02
        run_mod.run_scenario = mod.run_scenario
        run_mod.VARIABLES = mod.VARIABLES
        from petalsim import cli
        sys.exit(cli.main(sys.argv[1:]))
    '''))
    out = tmp_path / "o"
    with open(tmp_path / "stderr.txt", "w") as err_file:
        proc = subprocess.Popen([sys.executable, str(script), "run", "--preset", "servo", "--out", str(out),
                                 "--t-end", "100"], stdout=subprocess.PIPE, stderr=err_file, text=True)
    try:
        lines = LineReader(proc.stdout)
        lines.wait_for(lambda ln: ln.startswith("petalsim run: servo"), "first line")
        wait_until(lambda: (out / "results.nc").exists(), "results.nc", proc)   # a frame written
        proc.send_signal(signal.SIGINT)
        rc = wait_exit(proc)
        stdout = lines.rest()
    finally:
        stop([proc])
    stderr = (tmp_path / "stderr.txt").read_text()
    assert rc == 130, stderr
    assert "petalsim: interrupted" in stdout
    ds = xr.open_dataset(out / "results.nc", engine="h5netcdf")
    assert ds.attrs["status"] == "interrupted" and ds.sizes["time"] > 0
    ds.close()


BAD_FILES = {
    "missing field": '[laminate]\nmaterial = "custom"\n[laminate.custom]\nE1 = 181\n',
    "wrong unit": '[geometry]\naperture_radius = "500 kg"\n',
    "wrong type": '[mesh]\ncenter_n = "four"\n',
    "negative thickness": "[laminate]\nply_thickness = -0.125\n",
    "center larger than aperture": "[geometry]\ncenter_circumdiameter = 1200\n",
    "no such petal": '[petals.A9]\ndrive = "servo"\n',
    "unknown drive": '[petals.A1]\ndrive = "rocket"\n',
    "unknown key": '[simulation]\nt_end = 1\nsteps = 3\n',
    "invalid TOML": "[simulation\n",
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_bad_scenario_one_line_exit_2_nothing_written(backend, tmp_path, capsys, case):
    f = tmp_path / "bad.toml"
    f.write_text(BAD_FILES[case])
    before = set(tmp_path.iterdir())
    rc = run(f, "--out", tmp_path / "out", "--save-scenario", tmp_path / "saved.toml")
    cap = capsys.readouterr()
    assert rc == 2 and cap.out == ""
    assert len(cap.err.splitlines()) == 1 and cap.err.startswith("petalsim: error: ")
    assert set(tmp_path.iterdir()) == before                 # no out dir, no saved scenario


@pytest.mark.parametrize("argv, needle", [
    (["--preset", "nope"], "no preset 'nope'"),
    (["x.toml", "--preset", "servo"], "not both"),
    ([], "give a scenario file or --preset"),
    (["--preset", "servo", "--t-end", "-1"], "--t-end -1: simulation.t_end: must be > 0 s"),
    (["missing.toml"], "missing.toml: no such scenario file"),
])
def test_bad_command_lines(backend, tmp_path, capsys, argv, needle):
    before = set(tmp_path.iterdir())
    assert run(*argv, "--out", tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.splitlines()) == 1
    assert set(tmp_path.iterdir()) == before


def test_save_scenario_alone(tmp_path, capsys):
    f = tmp_path / "all.toml"
    assert run("--preset", "all-petals", "--save-scenario", f) == 0
    assert load_scenario(f) == PRESETS["all-petals"].scenario()
    assert run("--preset", "all-petals") == 2


def test_presets_and_schema_commands(capsys):
    assert cli.main(["presets"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == list(PRESETS)
    assert cli.main(["schema"]) == 0
    text = capsys.readouterr().out
    for key in ("geometry.aperture_radius", "petals.<A1..A8>.drive", "elastic.stiffness",
                "servo.law", "simulation.dt", "output.vtu_every"):
        assert key in text


def test_fast_variant_sets_every_sub_mirror_hybrid_and_adaptive_steps(tmp_path):
    """`petalsim run --fast` (and ps.fast): every sub-mirror by hybrid coordinates, adaptive
    steps, nothing else changed; written with --save-scenario."""
    import petalsim as ps
    from petalsim.cli import main
    base = ps.get_preset("all-petals")
    sc = ps.fast(base)
    assert sc.center.method == "hcm" and all(getattr(sc.petals, n).method == "hcm" for n in
                                              ("A1", "A2", "A3", "A4", "A5", "A6", "A7", "A8"))
    assert sc.simulation.step_control == "adaptive" and sc.simulation.tolerance == 2e-6
    assert sc.simulation.dt == base.simulation.dt
    assert ps.fast(sc) == sc
    path = tmp_path / "fast.toml"
    assert main(["run", "--preset", "all-petals", "--fast", "--save-scenario", str(path)]) == 0
    assert ps.load_scenario(path) == sc


def test_adaptive_option_sets_error_controlled_steps(tmp_path, capsys):
    """`petalsim run --adaptive` / `--tolerance TOL`: the scenario's steps error-controlled (at its
    own tolerance, or TOL), nothing else changed, the scenario file given before or after; a
    tolerance out of range is one line naming the option, and nothing is written."""
    import petalsim as ps
    from petalsim.cli import main
    base = ps.get_preset("elastic-hinge")
    path = tmp_path / "a.toml"
    assert main(["run", "--preset", "elastic-hinge", "--adaptive", "--save-scenario", str(path)]) == 0
    assert ps.load_scenario(path) == base.updated({"simulation": {"step_control": "adaptive"}})
    again = tmp_path / "b.toml"
    assert main(["run", "--adaptive", str(path), "--save-scenario", str(again)]) == 0
    assert ps.load_scenario(again) == ps.load_scenario(path)
    assert main(["run", "--preset", "elastic-hinge", "--tolerance", "3e-6", "--save-scenario", str(path)]) == 0
    sc = ps.load_scenario(path)
    assert sc == base.updated({"simulation": {"step_control": "adaptive", "tolerance": 3e-6}})
    assert main(["run", "--preset", "elastic-hinge", "--fast", "--tolerance", "5e-6",
                 "--save-scenario", str(path)]) == 0
    assert ps.load_scenario(path) == ps.fast(base).updated({"simulation": {"tolerance": 5e-6}})
    bad = tmp_path / "bad.toml"
    assert main(["run", "--preset", "elastic-hinge", "--tolerance", "-1", "--save-scenario", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "petalsim: error: --tolerance -1: must be > 0, got -1" and not bad.exists()
