"""Parameter sweeps on Dask: a real scheduler and two worker processes, results equal to serial
runs, resume after a kill, failed points recorded, bad sweep files refused."""
from __future__ import annotations

import json
import math
import socket
import subprocess

import numpy as np
import pytest

import petalsim as ps
from petalsim.cli import main
from petalsim.fdst.sweep import compute_metrics, load_sweep, run_point, settling_times
from waits import RUN, STARTUP, LineReader, deadline, stop

# a very coarse, very short elastic-hinge run (about a second each)
TINY = {
    "mesh.center_n": 4, "mesh.center_n_radial": 1, "mesh.petal_n_radial": 1, "mesh.petal_n_circ": 4,
    "simulation.t_end": "0.02 s", "simulation.dt": "1 ms", "output.every": 1,
    "simulation.reproducible": True,
}


def _toml_value(v):
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    return json.dumps(v)


def write_sweep(path, axes, set_=None, extra=""):
    lines = ['base = "elastic-hinge"', extra, "[set]"]
    lines += [f'"{k}" = {_toml_value(v)}' for k, v in {**TINY, **(set_ or {})}.items()]
    lines += ["[axes]"] + [f'"{k}" = {_toml_value(v)}' for k, v in axes.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


# The points run with simulation.reproducible: with the Newton reuse decided by measured time the
# machine's load can move a step cut between a sweep's run and the serial one (a surface RMS peak
# differed by 1.1e-6 relative once). Counted reuse leaves the solver's round-off (PARDISO's
# reproducible mode is per thread count, and workers may use another): compared to 1e-6 relative.
RTOL = 1e-6


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def scheduler():
    """A real `dask scheduler` and two `dask worker` processes (1 process x 1 thread each); each
    wait for them is bounded (tests/waits.py)."""
    from distributed import Client
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs = []
    try:
        sched = subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                  "--no-dashboard", "--no-show"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        procs.append(sched)
        LineReader(sched.stderr).wait_for(lambda ln: "Scheduler at" in ln, "'Scheduler at' from dask scheduler")
        for _ in range(2):
            procs.append(subprocess.Popen(["dask", "worker", addr, "--nworkers", "1", "--nthreads", "1",
                                           "--no-dashboard"],
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with Client(addr, timeout=STARTUP) as client:
            client.wait_for_workers(2, timeout=STARTUP)
            assert len(client.scheduler_info(n_workers=-1)["workers"]) == 2
        yield addr
    finally:
        stop(procs)


def _equal(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    both_nan = np.isnan(a) & np.isnan(b)
    return bool(np.all(both_nan | (np.abs(a - b) <= RTOL * np.maximum(np.abs(b), 1e-300))))


def test_cli_sweep_on_a_real_scheduler_equals_serial_runs(tmp_path, scheduler, capsys):
    f = write_sweep(tmp_path / "s.toml", {"elastic.stiffness": [20.0, 40.0],
                                          "elastic.damping": ["15 N mm s/deg", 25.0]})
    out = tmp_path / "out"
    with deadline(RUN, "the sweep"):
        assert main(["sweep", str(f), "--out", str(out), "--scheduler", scheduler]) == 0
    text = capsys.readouterr().out
    assert "4/4 points completed" in text and "best points by q0_deformation_peak" in text
    ds = ps.open_results(out / "sweep.nc")
    assert ds["q0_deformation_peak"].dims == ("elastic.stiffness", "elastic.damping")
    assert ds["elastic.stiffness"].attrs["units"] == "N mm/deg"
    assert list(ds["elastic.damping"].values) == [15.0, 25.0]
    assert ds["q0_deformation_peak"].attrs["units"] == "m"
    assert (ds["status"].values == "completed").all()
    assert sorted(p.name for p in (out / "plots").glob("*.png")) == sorted(
        f"{m}.png" for m in ds.data_vars if m not in ("status", "error", "point_id"))
    spec = load_sweep(f)
    for p in spec.points:                               # the same points, run serially here
        ref = compute_metrics(ps.run(p.scenario), spec.metrics)
        for m in spec.metrics:
            assert _equal(ds[m].values[p.index], ref[m]), (m, p.index)
        folder = out / "runs" / p.point_id
        assert ds["point_id"].values[p.index] == p.point_id
        assert ps.open_results(folder / "results.nc").attrs["status"] == "completed"
    assert float(ds["q0_deformation_peak"].values[1, 0]) > float(ds["q0_deformation_peak"].values[0, 0])


def test_resume_recomputes_only_the_missing_point(tmp_path, scheduler):
    f = write_sweep(tmp_path / "s.toml", {"elastic.stiffness": [20.0, 30.0, 40.0]})
    out = tmp_path / "out"
    with deadline(RUN, "the sweep"):
        ds1 = ps.sweep(f, out, scheduler=scheduler)
    assert ds1.attrs["n_run"] == 3 and ds1.attrs["n_completed"] == 3
    ids = list(ds1["point_id"].values)
    killed = out / "runs" / ids[1]
    (killed / "results.nc").unlink()                    # as if killed while this point ran
    (killed / "point.json").unlink()
    stamps = {i: (out / "runs" / i / "results.nc").stat().st_mtime_ns for i in ids if i != ids[1]}
    with deadline(RUN, "the resumed sweep"):
        ds2 = ps.sweep(f, out, scheduler=scheduler)
    assert ds2.attrs["n_run"] == 1 and ds2.attrs["n_skipped"] == 2
    assert {i: (out / "runs" / i / "results.nc").stat().st_mtime_ns for i in stamps} == stamps
    for m in ("q0_deformation_peak", "hinge_torque_peak"):
        assert _equal(ds2[m].values, ds1[m].values)
    with deadline(RUN, "the finished sweep"):
        ds3 = ps.sweep(f, out, scheduler=scheduler)     # all done: nothing runs
    assert ds3.attrs["n_run"] == 0


def test_failed_points_are_recorded_and_do_not_stop_the_sweep(tmp_path, scheduler):
    # each value is valid alone; dt 5 ms with t_end 4 ms is refused by the scenario
    f = write_sweep(tmp_path / "s.toml", {"simulation.dt": ["1 ms", "5 ms"],
                                          "simulation.t_end": ["0.02 s", "4 ms"]},
                    extra='metrics = ["q0_deformation_peak", "settling_time"]')
    with deadline(RUN, "the sweep"):
        ds = ps.sweep(f, tmp_path / "out", scheduler=scheduler)
    st = ds["status"].values
    assert st[1, 1] == "failed" and "simulation.dt" in ds["error"].values[1, 1]
    assert ds["point_id"].values[1, 1] == ""
    assert math.isnan(float(ds["q0_deformation_peak"].values[1, 1]))
    assert (st[[0, 0, 1], [0, 1, 0]] == "completed").all()
    assert ds.attrs["n_failed"] == 1 and ds.attrs["n_completed"] == 3
    assert set(ds.data_vars) == {"q0_deformation_peak", "settling_time", "status", "error", "point_id"}


def test_a_run_that_raises_is_a_failed_point(tmp_path, monkeypatch):
    import petalsim.fdst.run as fr

    def broken(*a, **k):
        raise RuntimeError("Newton diverged (test)")
    monkeypatch.setattr(fr, "run", broken)
    res = run_point(ps.get_preset("elastic-hinge").to_toml(), str(tmp_path / "p"), ["q0_deformation_peak"])
    assert res["status"] == "failed" and "Newton diverged" in res["error"]
    assert json.loads((tmp_path / "p" / "point.json").read_text())["status"] == "failed"


def test_local_cluster_by_default(tmp_path):
    f = write_sweep(tmp_path / "s.toml", {"elastic.stiffness": {"start": 20, "stop": 40, "num": 2}},
                    extra='metrics = ["q0_deformation_peak"]\nrank = "q0_deformation_peak"')
    with deadline(RUN, "the sweep on a local cluster"):
        ds = ps.sweep(f, tmp_path / "out", workers=1, progress=True)
    assert list(ds["elastic.stiffness"].values) == [20.0, 40.0]
    assert (ds["status"].values == "completed").all()
    assert (tmp_path / "out" / "plots" / "q0_deformation_peak.png").exists()


def _random_sweep(seed, n=3):
    return {"base": "elastic-hinge", "random": {"n": n, "seed": seed,
                                               "elastic.stiffness": {"uniform": ["20 N mm/deg", 40]},
                                               "elastic.damping": {"normal": [25, 1]}}}


def test_random_draws_are_seeded():
    """The draws are NumPy's default_rng(seed) stream, the fields in the file's order: the same
    seed draws the same values in any process, another seed other values."""
    a, b, other = load_sweep(_random_sweep(7)), load_sweep(_random_sweep(7)), load_sweep(_random_sweep(8))
    assert a.dims == ("sample",) and len(a.points) == 3
    assert a.random_fields == b.random_fields
    rng = np.random.default_rng(7)
    k_ref, c_ref = rng.uniform(20.0, 40.0, 3), rng.normal(25.0, 1.0, 3)
    k, k_unit = a.random_fields["elastic.stiffness"]
    c, _ = a.random_fields["elastic.damping"]
    np.testing.assert_array_equal(k, k_ref)
    np.testing.assert_array_equal(c, c_ref)
    assert k_unit == "N mm/deg"
    for name in ("elastic.stiffness", "elastic.damping"):
        assert np.all(np.asarray(other.random_fields[name][0]) != np.asarray(a.random_fields[name][0])), name
    for i, p in enumerate(a.points):                    # each sample's scenario carries its draws (SI)
        assert p.scenario.elastic.stiffness == pytest.approx(k_ref[i] * 1e-3 * 180 / math.pi, rel=1e-12)


def test_settling_time_definition():
    t = np.linspace(0.0, 1.0, 11)
    angle = np.array([0, .5, .9, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])[:, None]
    rate = np.gradient(angle[:, 0], t)[:, None]
    assert settling_times(t, angle, rate)[0] == pytest.approx(0.4)
    assert math.isnan(settling_times(t, np.zeros((11, 1)), np.zeros((11, 1)))[0])   # never moves
    held = np.zeros((11, 1))
    held[3] = 1e-12                                                                 # roundoff drift
    assert math.isnan(settling_times(t, held, np.gradient(held[:, 0], t)[:, None])[0])
    assert math.isnan(settling_times(t, t[:, None], np.ones((11, 1)))[0])           # still moving


BAD = [
    ('base = "no-such-preset"\n', "base"),
    ('base = "elastic-hinge"\nbogus = 1\n', "bogus"),
    ('base = "elastic-hinge"\n[axes]\n"elastic.stifness" = [1.0]\n', "elastic.stifness"),
    ('base = "elastic-hinge"\n[axes]\n"elastic.stiffness" = []\n', "axes.elastic.stiffness"),
    ('base = "elastic-hinge"\n[axes]\n"elastic.stiffness" = [20.0, -5.0]\n', "elastic.stiffness"),
    ('base = "elastic-hinge"\n[axes]\n"elastic.stiffness" = "abc"\n', "axes.elastic.stiffness"),
    ('base = "elastic-hinge"\n[axes]\n"mesh.center_n" = {start = 4, stop = 7, num = 2}\n', "mesh.center_n"),
    ('base = "elastic-hinge"\n[set]\n"simulation.dt" = "2 parsecs"\n', "simulation.dt"),
    ('base = "elastic-hinge"\nmetrics = ["peak_happiness"]\n', "metrics"),
    ('base = "elastic-hinge"\n[random]\nn = 2\nseed = 1\n"mesh.center_n" = {uniform = [4, 8]}\n',
     "random.mesh.center_n"),
    ('base = "elastic-hinge"\n[axes\n', "invalid TOML"),
]


@pytest.mark.parametrize("text,field", BAD)
def test_bad_sweep_files_exit_2_naming_the_field(tmp_path, capsys, text, field):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert main(["sweep", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err, err
    assert not out.exists()
