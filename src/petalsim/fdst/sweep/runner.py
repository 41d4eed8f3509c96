"""Running the points: one :func:`petalsim.run` per point on a Dask worker, content-hashed
folders so that a re-run skips what is done, failures recorded."""
from __future__ import annotations

import json
import os
import sys
import time as _time
from pathlib import Path

from ...io.folders import check_output_folder
from ..summary import compute_metrics
from .output import _dataset, best_points, write_plots
from .spec import _one_line, load_sweep



# ---- the worker's task -----------------------------------------------------------------------
def _threads_here(threads):
    if isinstance(threads, dict):
        try:
            from distributed import get_worker
            return threads.get(get_worker().address, 1)
        except (ImportError, ValueError):
            return 1
    return threads


def _write_json(path: Path, payload: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(payload, indent=1, allow_nan=True))
    os.replace(tmp, path)


def run_point(toml_text: str, folder: str, metrics, threads=None) -> dict:
    """Run one point (the Dask task): ``petalsim.run`` into ``folder`` with no VTU and no plots,
    then its metrics into ``folder/point.json``. Returns ``{status, error, metrics, wall_time}``;
    never raises for a failed run."""
    import warnings

    from ..run import run
    from ..scenario import Scenario
    from ...threads import set_threads
    n = _threads_here(threads)
    if n:
        set_threads(n)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "point.json").unlink(missing_ok=True)
    t0 = _time.perf_counter()
    try:
        sc = Scenario.from_toml(toml_text)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = run(sc, folder, vtu=False, plots=False, force=True)
        status = str(ds.attrs.get("status"))
        error = "" if status == "completed" else _one_line(ds.attrs.get("stop_reason", status))
        values = compute_metrics(ds, metrics)
    except Exception as exc:               # recorded: a failed point does not stop the sweep
        status, error = "failed", _one_line(f"{type(exc).__name__}: {exc}")
        values = {}
    result = {"status": "completed" if status == "completed" else "failed", "run_status": status,
              "error": error, "metrics": values, "wall_time": _time.perf_counter() - t0}
    _write_json(folder / "point.json", result)
    return result


def _done(folder: Path, metrics) -> dict | None:
    """The recorded result of a finished point, or None (not run, failed, or other metrics)."""
    try:
        rec = json.loads((folder / "point.json").read_text())
    except (OSError, ValueError):
        return None
    if rec.get("status") != "completed" or not (folder / "results.nc").exists():
        return None
    if not all(m in rec.get("metrics", {}) for m in metrics):
        return None
    return rec


# ---- the sweep -------------------------------------------------------------------------------
def _client(scheduler, workers):
    from distributed import Client, LocalCluster
    if scheduler is not None:
        return Client(scheduler), None
    from ...threads import available_cores
    n = workers or available_cores()
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=40)
    return Client(cluster), cluster


def _thread_plan(client, threads_per_worker):
    """Threads of petalsim's kernel per worker: given, else the cores of the worker's host shared
    evenly by the workers on that host (workers x threads = cores)."""
    if threads_per_worker is not None:
        from ...threads import _parse
        return _parse(threads_per_worker, "threads_per_worker")
    from ...threads import available_cores
    cores = client.run(available_cores)
    info = client.scheduler_info(n_workers=-1)["workers"] if _accepts_n_workers(client) else \
        client.scheduler_info()["workers"]
    per_host: dict = {}
    for addr, w in info.items():
        per_host.setdefault(w.get("host"), []).append(addr)
    plan = {}
    for addrs in per_host.values():
        for a in addrs:
            plan[a] = max(1, cores.get(a, 1) // len(addrs))
    return plan


def _accepts_n_workers(client) -> bool:
    import inspect
    return "n_workers" in inspect.signature(client.scheduler_info).parameters


class _Bar:
    def __init__(self, total, stream=None):
        self.total, self.stream = total, stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def update(self, done, failed, skipped):
        line = f"sweep: {done}/{self.total} points done ({failed} failed, {skipped} already done)"
        if self.tty:
            n = round(28 * done / max(self.total, 1))
            self.stream.write("\r[" + "#" * n + "." * (28 - n) + "] " + line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self):
        if self.tty:
            self.stream.write("\n")
        self.stream.flush()


def sweep(sweep_file_or_dict, out, *, scheduler=None, workers=None, threads_per_worker=None,
          progress=False, force=False):
    """Run a parameter sweep and return it as an :class:`xarray.Dataset` (also ``out/sweep.nc``).

    Parameters
    ----------
    sweep_file_or_dict
        A sweep TOML file or a dict of its content (see the module docstring).
    out
        The sweep folder: ``sweep.nc``, ``sweep.toml``, ``plots/``, ``runs/<id>/`` per point.
        Running the same sweep into it again skips the points already done.
    scheduler
        Address of a running Dask scheduler (``tcp://HOST:PORT``) or a ``distributed.Client``;
        None starts a local cluster of ``workers`` processes (default: one per core).
    threads_per_worker
        Threads of petalsim's kernel in each point (default: the host's cores / its workers).
    progress
        Print a line per point done (a bar on a terminal) on stderr.
    force
        Recompute every point, also those already done.

    Returns
    -------
    Dataset over the axes (coordinates in display units, ``units`` attributes) of every metric
    (SI) plus ``status`` ("completed" or "failed"), ``error`` and ``point_id``; attributes
    ``n_points``, ``n_completed``, ``n_failed``, ``n_run`` (points computed by this call),
    ``n_skipped`` (already done), ``wall_time`` [s], ``best`` (the table of best points).
    """
    spec = load_sweep(sweep_file_or_dict)
    out = check_output_folder(out, force=force, resumable="runs", hint="add force=True (--force)")
    t0 = _time.perf_counter()
    out.mkdir(exist_ok=True)
    (out / "runs").mkdir(exist_ok=True)
    if spec.text:
        (out / "sweep.toml").write_text(spec.text)
    results: dict[int, dict] = {}
    todo = []
    for k, p in enumerate(spec.points):
        if p.scenario is None:
            results[k] = {"status": "failed", "error": p.error, "metrics": {}}
            continue
        folder = (out / "runs" / p.point_id).resolve()
        rec = None if force else _done(folder, spec.metrics)
        if rec is not None:
            results[k] = rec
        else:
            todo.append((k, p, folder))
    n_skipped = sum(1 for r in results.values() if r["status"] == "completed")
    bar = _Bar(len(spec.points)) if progress else None
    failed = sum(1 for r in results.values() if r["status"] != "completed")
    if bar:
        bar.update(len(results), failed, n_skipped)
    if todo:
        from distributed import Client, as_completed
        if isinstance(scheduler, Client):
            client, cluster, own = scheduler, None, False
        else:
            client, cluster = _client(scheduler, workers)
            own = True
        try:
            threads = _thread_plan(client, threads_per_worker)
            futures = {}
            for k, p, folder in todo:
                f = client.submit(run_point, p.scenario.to_toml(), str(folder), spec.metrics, threads,
                                  key=f"petalsim-point-{p.point_id}-{os.getpid()}-{_time.time_ns()}",
                                  pure=False, retries=0)
                futures[f] = k
            for f in as_completed(futures):
                k = futures[f]
                try:
                    results[k] = f.result()
                except Exception as exc:           # the worker died, or the task could not run
                    results[k] = {"status": "failed", "error": _one_line(f"{type(exc).__name__}: {exc}"),
                                  "metrics": {}}
                if results[k]["status"] != "completed":
                    failed += 1
                if bar:
                    bar.update(len(results), failed, n_skipped)
        finally:
            if own:
                client.close()
                if cluster is not None:
                    cluster.close()
    if bar:
        bar.close()
    ds = _dataset(spec, results)
    ds.attrs.update(n_run=len(todo), n_skipped=n_skipped, wall_time=_time.perf_counter() - t0)
    ds.attrs["best"] = "\n".join(best_points(ds))
    tmp = out / "sweep.nc.tmp"
    ds.to_netcdf(tmp, engine="h5netcdf")
    os.replace(tmp, out / "sweep.nc")
    write_plots(ds, out / "plots")
    return ds
