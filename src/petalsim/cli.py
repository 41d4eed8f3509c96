"""The ``petalsim`` command line: a thin layer over the library (one parser per subcommand).

    petalsim verify [--json FILE] [--telescope]   verification cases and mesh convergence
    petalsim presets                  list the built-in scenarios, one line each, name first
    petalsim schema [--markdown]      every scenario key: default, unit, allowed values, meaning
    petalsim run [SCENARIO.toml | --preset NAME] --out DIR [--t-end S] [--adaptive] [--tolerance TOL] [--fast] [--force] [--save-scenario FILE]
                                      run a deployment: DIR/results.nc, DIR/scenario.toml,
                                      DIR/plots/*.png, DIR/vtu/mirror.pvd; prints a summary
    petalsim sweep SWEEP.toml --out DIR [--scheduler tcp://HOST:PORT] [--workers N] [--force]
                                      a parameter sweep on Dask: DIR/sweep.nc, DIR/plots/
    petalsim paper --out DIR [--quick] [--force]
                                      every paper simulation run and reported: DIR/report.html
                                      (self-contained), DIR/report.md + figures/, DIR/paper.json
    petalsim --version | -v/--log-level LEVEL   (python -m petalsim works the same)

Exit codes: 0 done, 1 the simulation failed, 2 bad input (one line on stderr, nothing written),
130 interrupted (Ctrl-C; the files hold what was computed).
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

from .errors import InputError
from .io.folders import check_output_folder, output_folder


def _cmd_verify(args) -> int:
    from .verify import cases

    print(f"petalsim verify: {len(cases.CASES)} cases against published references", flush=True)
    print(f"{'':5s}{'case':<28s} {'quantity':<34s} {'computed':>13s} {'reference':>13s} {'rel.err':>9s}")
    checks = []
    t0 = time.perf_counter()
    for case in cases.CASES:
        t = time.perf_counter()
        result = case()
        for c in result:
            print(c.line(), flush=True)
        checks.extend(result)
        print(f"     ({case.__name__}: {time.perf_counter() - t:.1f} s)", flush=True)
    print("\nMesh convergence, pinched hemisphere (MacNeal & Harder 1985, u_A ref. 0.094):")
    print(f"{'n x n':>7s} {'dofs':>7s} {'u_A assumed':>12s} {'u_A compatible':>15s} {'err assumed':>12s}")
    table = cases.hemisphere_convergence()
    for n, ndof, uf, ur, err in table:
        print(f"{n:>7d} {ndof:>7d} {uf:>12.6f} {ur:>15.6f} {err:>12.2e}")
    from .fdst import convergence
    print("\nTelescope mesh convergence (default mesh, twice and four times finer; Richardson):")
    rows = convergence.clamped_petal() + convergence.center_on_hub() + convergence.deployed_modes()
    runs = []
    if args.telescope:
        print("  (the deployed mirror on three nested meshes, then the telescope presets: hours on 2 cores)",
              flush=True)
        rows += convergence.deployed_mirror()
        trows, runs = convergence.telescope(progress=lambda msg: print(f"  running {msg}", flush=True))
        rows += trows
    print(convergence.format_table(rows))
    n_fail = sum(not c.passed for c in checks)
    print(f"\n{len(checks) - n_fail} passed, {n_fail} failed ({time.perf_counter() - t0:.0f} s)")
    if args.json:
        payload = {"checks": [c.as_dict() for c in checks],
                   "hemisphere_convergence": [dict(zip(("n", "n_dof", "u_assumed", "u_compatible",
                                                        "rel_error_assumed"), r)) for r in table],
                   "telescope_convergence": [r.as_dict() for r in rows],
                   "telescope_runs": runs}
        with open(args.json, "w") as fh:
            json.dump(payload, fh, indent=1, default=float)
        print(f"wrote {args.json}")
    return 0 if n_fail == 0 else 1


def _cmd_presets(args) -> int:
    from .fdst.presets import PRESETS

    w = max(len(n) for n in PRESETS)
    for p in PRESETS.values():
        print(f"{p.name:<{w}}  {p.description}")
    return 0


def _cmd_schema(args) -> int:
    from .fdst.scenario import format_schema

    sys.stdout.write(format_schema(markdown=args.markdown))
    return 0


def _scenario_arg(args):
    """The scenario of a SCENARIO.toml argument or ``--preset NAME`` (exactly one of them)."""
    if args.scenario and args.preset:
        raise InputError(f"give either a scenario file or --preset, not both "
                         f"(got {args.scenario!r} and --preset {args.preset!r})")
    if not args.scenario and not args.preset:
        raise InputError("give a scenario file or --preset NAME (petalsim presets lists them)")
    if args.scenario:
        from .fdst.scenario import load_scenario
        return load_scenario(args.scenario)
    from .fdst.presets import get_preset
    try:
        return get_preset(args.preset)
    except InputError as exc:                          # the CLI names its own option
        raise InputError(f"--{exc}") from None


def _load_scenario_for_run(args):
    """Validate everything the run needs; raises InputError (one line) before anything is written."""
    from .fdst.inputs import resolve_scenario

    sc = _scenario_arg(args)
    if getattr(args, "refine", None) is not None:
        from .fdst.refine import refine
        try:
            sc = refine(sc, args.refine)
        except InputError as exc:
            raise InputError(f"--refine {args.refine}: {str(exc).removeprefix('refine: ')}") from None
    if getattr(args, "fast", False):
        from .fdst.presets import fast
        sc = fast(sc)
    tol = getattr(args, "tolerance", None)
    if getattr(args, "adaptive", False) or tol is not None:
        sim = {"step_control": "adaptive"}
        if tol is not None:
            sim["tolerance"] = tol
        try:
            sc = sc.updated({"simulation": sim})
        except InputError as exc:
            raise InputError(f"--tolerance {tol:g}: {str(exc).removeprefix('simulation.tolerance: ')}") from None
    if args.t_end is not None:
        try:
            sc = resolve_scenario(sc, args.t_end)
        except InputError as exc:
            raise InputError(f"--t-end {args.t_end:g}: {str(exc).removeprefix('t_end: ')}") from None
    if args.out is None and args.save_scenario is None:
        raise InputError("--out DIR is required (or --save-scenario FILE alone to only write the scenario)")
    out = Path(args.out) if args.out is not None else None
    if out is not None:
        check_output_folder(out, force=args.force, field="--out",
                            hint="add --force to replace the results of an earlier run there")
    if args.save_scenario is not None:
        save = Path(args.save_scenario)
        if save.is_dir() or not save.parent.is_dir():
            raise InputError(f"--save-scenario: cannot write {save} (a directory, or its parent does not exist)")
    return sc, out


class _StopRequest:
    """``should_stop`` for the run: set by SIGINT/SIGTERM; a second Ctrl-C raises at once."""

    def __init__(self):
        self.requested = None
        self._old = {}

    def __call__(self) -> bool:
        return self.requested is not None

    def _handler(self, signum, frame):
        if self.requested is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.requested = signal.Signals(signum).name
        print(f"\npetalsim: {self.requested}: stopping after this step (Ctrl-C again to abort now)",
              file=sys.stderr, flush=True)

    def __enter__(self):
        for s in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[s] = signal.signal(s, self._handler)
            except ValueError:          # not the main thread: KeyboardInterrupt still works
                pass
        return self

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)
        return False


def _cmd_run(args) -> int:
    import warnings

    from .fdst.run import run
    from .fdst.summary import format_summary
    from .progress import format_duration

    from .threads import set_threads
    sc, out = _load_scenario_for_run(args)
    if args.threads is not None:
        try:
            set_threads(args.threads)
        except InputError as exc:
            raise InputError(f"--{exc}") from None
    if out is None:                                   # --save-scenario alone
        sc.save(args.save_scenario)
        print(f"petalsim: wrote {args.save_scenario} ({sc.name}: {sc.summary()})")
        return 0
    if args.save_scenario is not None:
        sc.save(args.save_scenario)
    if not sc.deploying:
        print(f"petalsim: warning: no petal deploys in {sc.name!r} (every drive is 'hold'): the run "
              "only holds the folded mirror", file=sys.stderr, flush=True)
    print(f"petalsim run: {sc.name}: {sc.summary()} -> {out}/", flush=True)
    error = None
    with _StopRequest() as stop, warnings.catch_warnings():
        warnings.simplefilter("ignore")                # the warning was printed above
        try:
            ds = run(sc, out, progress=True, force=args.force, should_stop=stop)
        except InputError:                             # refused before anything was written
            raise
        except Exception as exc:                       # a bug: results kept, traceback written
            error = exc
            from .io.netcdf import open_results
            ds = open_results(out / "results.nc")
    a = ds.attrs
    status, message = str(a.get("status")), " ".join(str(a.get("stop_reason", "")).split())
    if status == "interrupted" and stop.requested and "user" in message:
        message = f"stopped on {stop.requested} ({message})"
    if error is not None:
        message = f"{type(error).__name__}: {error}"
    reached = f"t = {float(ds.time.values[-1]):g} s" if ds.sizes.get("time", 0) else "no output"
    files = [str(out / "results.nc"), str(out / "scenario.toml")]
    pngs = sorted((out / "plots").glob("*.png")) if (out / "plots").is_dir() else []
    if pngs:
        files.append(f"{len(pngs)} plots in {out / 'plots'}")
    if (out / "vtu" / "mirror.pvd").exists():
        n = len(list((out / "vtu").glob("mirror_*.vtu")))
        files.append(f"{out / 'vtu' / 'mirror.pvd'} ({n} frames)")
    if (out / "traceback.txt").exists():
        files.append(f"traceback in {out / 'traceback.txt'}")
    print(f"petalsim: {status}: {message or status} ({reached} of {sc.simulation.t_end:g} s, "
          f"{a.get('n_steps', -1)} steps, {format_duration(float(a.get('wall_time', 0.0)))} wall)", flush=True)
    for line in format_summary(ds)[1:]:
        print(f"  {line}")
    print(f"  files: {', '.join(files)}", flush=True)
    return {"completed": 0, "interrupted": 130}.get(status, 1)


def _cmd_modes(args) -> int:
    from .fdst.modes import format_modes, modes
    from .units import deg_to_rad

    sc = _scenario_arg(args)
    if args.out is not None:
        output_folder(args.out, field="--out")
    angle = None if args.at_angle is None else deg_to_rad(args.at_angle)
    try:
        ds = modes(sc, at_angle=angle, deployed=args.deployed, count=args.count, out=args.out,
                   force=args.force)
    except InputError as exc:
        msg = str(exc).replace("at_angle:", "--at-angle:").replace("count:", "--count:")
        raise InputError(msg) from None
    print(f"petalsim modes: {sc.name}, {ds.attrs['state']} ({sc.support}; {ds.attrs['linearization']})")
    for line in format_modes(ds):
        print(f"  {line}")
    if args.out is not None:
        print(f"  files: {Path(args.out) / 'modes.nc'}, {Path(args.out) / 'modes.vtu'}")
    return 0


def _cmd_sweep(args) -> int:
    from .fdst.sweep import load_sweep, sweep

    load_sweep(args.sweep)                          # a bad sweep file: one line, nothing written
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: must be >= 1, got {args.workers}")
    ds = sweep(args.sweep, args.out, scheduler=args.scheduler, workers=args.workers,
               progress=True, force=args.force)
    a = ds.attrs
    print(f"petalsim sweep: {a['n_completed']}/{a['n_points']} points completed, {a['n_failed']} "
          f"failed ({a['n_run']} run now, {a['n_skipped']} already done) -> {Path(args.out) / 'sweep.nc'}")
    for line in a.get("best", "").splitlines():
        print(f"  {line}")
    for status, err in zip(ds["status"].values.ravel(), ds["error"].values.ravel()):
        if status != "completed":
            print(f"  failed point: {err}")
    return 0 if a["n_failed"] == 0 else 1


def _cmd_paper(args) -> int:
    from .report import paper

    res = paper(args.out, quick=args.quick, force=args.force, progress=lambda m: print(m, flush=True))
    return 0 if not res["failed"] else 1


def _cmd_export_opd(args) -> int:
    from .fdst.opd_export import export_opd

    try:
        paths = export_opd(args.results, args.time, args.out, args.samples)
    except InputError as exc:                          # the CLI names its own option
        raise InputError(f"--{exc}" if not str(exc).startswith("results") else str(exc)) from None
    print("\n".join(str(p) for p in paths))
    return 0


def build_parser() -> argparse.ArgumentParser:
    from ._version import __version__
    p = argparse.ArgumentParser(prog="petalsim", description="Deployment dynamics of flexible "
                                "segmented space-telescope mirrors (ANCF shells, multibody).")
    p.add_argument("--version", action="version", version=f"petalsim {__version__}")
    p.add_argument("-v", "--log-level", nargs="?", const="info", default=None,
                   choices=("debug", "info", "warning", "error"),
                   help="show log messages of this level and above (-v: info: step cuts, restarts)")
    sub = p.add_subparsers(dest="command", required=True)
    v = sub.add_parser("verify", help="run the element verification cases against references")
    v.add_argument("--json", metavar="FILE", help="also write every check as JSON")
    v.add_argument("--telescope", action="store_true",
                   help="also run the telescope presets' mesh convergence study (hours)")
    v.set_defaults(func=_cmd_verify)
    pr = sub.add_parser("presets", help="list the built-in scenarios (name first)")
    pr.set_defaults(func=_cmd_presets)
    sc = sub.add_parser("schema", help="list every scenario key with default, unit and meaning")
    sc.add_argument("--markdown", action="store_true", help="as a Markdown table")
    sc.set_defaults(func=_cmd_schema)
    r = sub.add_parser("run", help="run a deployment scenario",
                       description="Run a deployment: writes DIR/results.nc as the run goes, "
                       "DIR/scenario.toml, DIR/vtu/mirror.pvd + VTU frames, and DIR/plots/*.png "
                       "at the end, and prints a summary of the key figures.")
    r.add_argument("scenario", nargs="?", metavar="SCENARIO.toml", help="scenario file")
    r.add_argument("--preset", metavar="NAME", help="a built-in scenario (petalsim presets)")
    r.add_argument("--out", "-o", metavar="DIR", help="output directory (created)")
    r.add_argument("--t-end", type=float, metavar="SECONDS", help="override simulation.t_end")
    r.add_argument("--save-scenario", metavar="FILE",
                   help="write the complete scenario as TOML (without --out: write it and stop)")
    r.add_argument("--force", action="store_true",
                   help="replace the results of an earlier run in a non-empty --out folder")
    r.add_argument("--threads", metavar="N",
                   help="threads of the shell kernel and the sparse solver (default: "
                        "PETALSIM_THREADS, else every core); results agree to 1e-10 whatever it is")
    r.add_argument("--adaptive", action="store_true",
                   help="error-controlled steps (simulation.step_control = adaptive) at the scenario's "
                        "simulation.tolerance (1e-6 unless set): the elastic hinge's and all-petals' 10 s "
                        "in about real time or faster, peak Q0 within 1%% of the fixed 1 ms run")
    r.add_argument("--tolerance", type=float, metavar="TOL",
                   help="error-controlled steps at the local tolerance TOL (implies --adaptive; "
                        "with --fast, in place of its 2e-6)")
    r.add_argument("--refine", type=int, metavar="K",
                   help="the scenario's shell meshes refined K times in every direction, nested "
                        "(every mesh.* count times K, the gradings kept): the convergence check")
    r.add_argument("--fast", action="store_true",
                   help="every sub-mirror by hybrid coordinates and adaptive steps (the sweep "
                        "setting: faster than real time on all-petals, peak Q0 within 1%% of the ANCF run)")
    r.set_defaults(func=_cmd_run)
    mo = sub.add_parser("modes", help="natural frequencies and mode shapes of the telescope at an opening, no run",
                        description="Natural frequencies and mode shapes of the constrained telescope "
                                    "linearized about the stress-free mirror at rest at an opening angle.")
    mo.add_argument("scenario", nargs="?", metavar="SCENARIO.toml", help="scenario file")
    mo.add_argument("--preset", metavar="NAME", help="a built-in scenario (petalsim presets)")
    where = mo.add_mutually_exclusive_group()
    where.add_argument("--at-angle", type=float, metavar="DEG",
                       help="the deploying petals at this opening angle [deg] (0 folded); default: the folded start")
    where.add_argument("--deployed", action="store_true", help="every petal deployed, hinges locked")
    mo.add_argument("--count", type=int, metavar="N", help="number of modes (default: modes.count)")
    mo.add_argument("--out", "-o", metavar="DIR", help="also write DIR/modes.nc and DIR/modes.vtu")
    mo.add_argument("--force", action="store_true", help="replace the files of an earlier run in DIR")
    mo.set_defaults(func=_cmd_modes)

    sw = sub.add_parser("sweep", help="run a parameter sweep on Dask (local cluster or a scheduler)",
                        description="Run every point of a sweep file (the product of its axes) as "
                        "one run on a Dask worker: DIR/sweep.nc, DIR/plots/<metric>.png, "
                        "DIR/runs/<id>/ per point; points already done are skipped.")
    sw.add_argument("sweep", metavar="SWEEP.toml", help="sweep file")
    sw.add_argument("--out", "-o", metavar="DIR", required=True, help="sweep folder (created; reused to resume)")
    sw.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                    help="a running Dask scheduler (default: a local cluster)")
    sw.add_argument("--workers", type=int, metavar="N", help="local cluster: worker processes (default: cores)")
    sw.add_argument("--force", action="store_true", help="recompute the points already done")
    sw.set_defaults(func=_cmd_sweep)
    ex = sub.add_parser("export-opd", help="write a run's aperture OPD map as FITS (poppy, hcipy)",
                        description="Write the on-axis OPD [m] of the deployed aperture at a kept surface "
                        "map time as DIR/opd.fits (poppy's sign and keywords, surface error and segment "
                        "map as extra HDUs) and DIR/transmission.fits.")
    ex.add_argument("results", metavar="RESULTS.nc", help="results.nc of a run")
    ex.add_argument("--time", type=float, required=True, metavar="T", help="the map time [s] (optics.map_times)")
    ex.add_argument("--samples", type=int, metavar="N", help="pixels across the aperture diameter (default: optics.pupil_samples)")
    ex.add_argument("--out", "-o", metavar="DIR", required=True, help="output folder (created)")
    ex.set_defaults(func=_cmd_export_opd)
    pa = sub.add_parser("paper", help="run every simulation of the paper and write the report",
                        description="Run the paper's presets (method comparison with three methods, "
                        "elastic hinge and servo, three deployment strategies), draw its Figs. 10-23, "
                        "compare its statements with petalsim's numbers and write DIR/report.html "
                        "and DIR/report.md. Completed runs in DIR/runs are reused.")
    pa.add_argument("--out", "-o", metavar="DIR", required=True, help="report folder (created; reused to resume)")
    pa.add_argument("--quick", action="store_true",
                    help="every run 0.3 s on a coarse mesh: a smoke test of the pipeline (minutes)")
    pa.add_argument("--force", action="store_true", help="rerun every simulation (and write into a non-empty DIR)")
    pa.set_defaults(func=_cmd_paper)
    return p


def _setup_logging(level: str) -> None:
    import logging
    logging.basicConfig(level=getattr(logging, level.upper()), stream=sys.stderr,
                        format="petalsim %(levelname)s %(name)s: %(message)s")
    logging.getLogger("numba").setLevel(logging.WARNING)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.log_level:
        _setup_logging(args.log_level)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"petalsim: error: {' '.join(str(exc).splitlines())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("petalsim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
