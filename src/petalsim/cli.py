"""The ``petalsim`` command line: a thin layer over the library.

    petalsim verify [--json FILE] [--telescope]   verification cases and mesh convergence
    petalsim presets                  list the built-in scenarios, one line each, name first
    petalsim schema [--markdown]      every scenario key: default, unit, allowed values, meaning
    petalsim run [SCENARIO.toml | --preset NAME] --out DIR [--t-end S] [--save-scenario FILE]
                                      run a deployment: DIR/results.nc, DIR/*.png, DIR/mirror.pvd

Exit codes: 0 done, 1 the simulation failed, 2 bad input (one line on stderr, nothing written),
130 interrupted (Ctrl-C; the files hold what was computed).
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import time

from .errors import InputError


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
    from .verify import convergence
    print("\nTelescope mesh convergence (default mesh, twice and four times finer; Richardson):")
    rows = convergence.clamped_petal() + convergence.center_on_hub()
    runs = []
    if args.telescope:
        print("  (the telescope presets: hours on 2 cores)", flush=True)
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
    from .scenario import format_schema

    sys.stdout.write(format_schema(markdown=args.markdown))
    return 0


def _load_scenario_for_run(args):
    """Validate everything the run needs; raises InputError (one line) before anything is written."""
    from pathlib import Path

    from .fdst.presets import get_preset
    from .scenario import load_scenario

    if args.scenario and args.preset:
        raise InputError(f"give either a scenario file or --preset, not both "
                         f"(got {args.scenario!r} and --preset {args.preset!r})")
    if not args.scenario and not args.preset:
        raise InputError("give a scenario file or --preset NAME (petalsim presets lists them)")
    sc = load_scenario(args.scenario) if args.scenario else get_preset(args.preset)
    if args.t_end is not None:
        try:
            sc = sc.updated({"simulation": {"t_end": args.t_end}})
        except InputError as exc:
            raise InputError(f"--t-end {args.t_end:g}: {exc}") from None
    if args.out is None and args.save_scenario is None:
        raise InputError("--out DIR is required (or --save-scenario FILE alone to only write the scenario)")
    out = Path(args.out) if args.out is not None else None
    if out is not None and out.exists() and not out.is_dir():
        raise InputError(f"--out: {out} exists and is not a directory")
    if out is not None and not out.exists() and not out.parent.is_dir():
        raise InputError(f"--out: the parent directory of {out} does not exist")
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


def _run_backend():
    """The simulation entry point and the catalogue of result variables (lead's fdst modules)."""
    from .fdst.metrics import VARIABLES
    from .fdst.run import run_scenario

    return run_scenario, VARIABLES


def _cmd_run(args) -> int:
    import traceback
    from pathlib import Path

    from . import __version__
    from .io.netcdf import ResultsWriter
    from .io.vtk import MirrorAnimation
    from .progress import ProgressBar, format_duration

    sc, out = _load_scenario_for_run(args)
    if out is None:                                   # --save-scenario alone
        sc.save(args.save_scenario)
        print(f"petalsim: wrote {args.save_scenario} ({sc.name}: {sc.summary()})")
        return 0
    try:
        run_scenario, variables = _run_backend()
    except ImportError as exc:
        print(f"petalsim: error: the simulation backend is not available ({exc})", file=sys.stderr)
        return 1
    if args.save_scenario is not None:
        sc.save(args.save_scenario)
    out.mkdir(exist_ok=True)
    from .plots import PLOTS
    for stale in ("traceback.txt", *(spec.file for spec in PLOTS)):   # from an earlier run here
        (out / stale).unlink(missing_ok=True)
    print(f"petalsim run: {sc.name}: {sc.summary()} -> {out}/", flush=True)
    toml = sc.to_toml()
    writer = ResultsWriter(out / "results.nc", variables,
                           attrs={"title": f"petalsim F-DST deployment: {sc.name}",
                                  "scenario_name": sc.name, "scenario_description": sc.description,
                                  "scenario": toml, "petalsim_version": __version__,
                                  "units_convention": "SI (m, kg, s, rad, N, J); each variable's "
                                                      "units attribute"})
    anim = MirrorAnimation(out) if sc.output.vtu_every > 0 else None
    bar = ProgressBar(sc.simulation.t_end)
    dt = sc.simulation.dt

    def on_output(frame):
        writer.append(frame.time, frame.values)
        cells = getattr(frame, "mesh_cells", None)
        if anim is not None and cells is not None and anim.quads is None:
            anim.set_mesh(*cells)
        surface = getattr(frame, "surface", None)
        if anim is not None and surface is not None:
            anim.write(frame.time, *surface)
        step = getattr(frame, "step", None)
        bar.update(frame.time, step if step is not None else round(frame.time / dt))

    t0 = time.perf_counter()
    n_steps, tb_file = None, None
    with _StopRequest() as stop:
        try:
            summary = run_scenario(sc, on_output=on_output, should_stop=stop)
            status, message = str(summary.status), str(summary.message)
            n_steps = getattr(summary, "n_steps", None)
        except KeyboardInterrupt:
            status, message = "interrupted", "interrupted by Ctrl-C"
        except Exception as exc:
            status, message = "failed", f"{type(exc).__name__}: {exc}"
            tb_file = out / "traceback.txt"
            tb_file.write_text(traceback.format_exc())
    if status == "interrupted" and stop.requested and not message:
        message = f"stopped on {stop.requested}"
    wall = time.perf_counter() - t0
    writer.close(status, message, attrs={"wall_time": wall,
                                         "n_steps": -1 if n_steps is None else int(n_steps)})
    if anim is not None:
        anim.close()
    bar.close()
    pngs = []
    if sc.output.plots and writer.n_frames:
        from .plots import write_plots
        pngs = write_plots(writer.path, out)
    reached = f"t = {writer.last_time:g} s" if writer.n_frames else "no output"
    files = [f"{writer.path}", f"{len(pngs)} plots"]
    if anim is not None:
        files.append(f"{anim.pvd_path} ({anim.n_frames} frames)")
    if tb_file is not None:
        files.append(f"traceback in {tb_file}")
    steps = f", {n_steps} steps" if n_steps is not None else ""
    print(f"petalsim: {status}: {' '.join(message.split()) or status} ({reached} of "
          f"{sc.simulation.t_end:g} s{steps}, {format_duration(wall)} wall); "
          f"files: {', '.join(files)}", flush=True)
    return {"completed": 0, "interrupted": 130}.get(status, 1)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="petalsim", description="Deployment dynamics of flexible "
                                "segmented space-telescope mirrors (ANCF shells, multibody).")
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
                       "DIR/mirror.pvd + VTU frames, and DIR/*.png plots at the end.")
    r.add_argument("scenario", nargs="?", metavar="SCENARIO.toml", help="scenario file")
    r.add_argument("--preset", metavar="NAME", help="a built-in scenario (petalsim presets)")
    r.add_argument("--out", "-o", metavar="DIR", help="output directory (created)")
    r.add_argument("--t-end", type=float, metavar="SECONDS", help="override simulation.t_end")
    r.add_argument("--save-scenario", metavar="FILE",
                   help="write the complete scenario as TOML (without --out: write it and stop)")
    r.set_defaults(func=_cmd_run)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"petalsim: error: {' '.join(str(exc).split(chr(10)))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("petalsim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
