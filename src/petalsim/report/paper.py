"""``petalsim paper``: every simulation of the paper (You, Liang, Yu & Wen 2021) run and reported.

Runs the paper's presets (the method comparison with each of the three methods, the elastic hinge
and the servo, the three deployment strategies), draws the paper's Figs. 10 to 23 from them
(:mod:`petalsim.report.figures`), compares petalsim's numbers with each statement of the paper
(:mod:`petalsim.report.statements`), puts the hand estimates of :mod:`petalsim.fdst.estimates`
beside the simulated peaks, and adds the mesh-convergence table of ``petalsim verify`` and a
step-size check. Writes ``DIR/report.html`` (self-contained), ``DIR/report.md`` with
``DIR/figures/figNN.png``, ``DIR/paper.json`` (the numbers) and ``DIR/runs/<key>/`` (each run's
results.nc and scenario.toml). A run already in ``DIR/runs`` with the same scenario and status
completed is reused (an interrupted report resumes), unless ``force``.

``quick=True`` runs every preset for 0.3 s on a coarse mesh: a smoke test of the whole pipeline
(its numbers are not the paper's and the report says so).

Workflow::

    import petalsim as ps
    report = ps.paper("paper", quick=True)          # {"html": path, "md": path, "runs": {...}}
"""
from __future__ import annotations

import json
import math
import shutil
import time
from dataclasses import dataclass
from pathlib import Path


from .._version import __version__
from ..errors import InputError
from ..io.folders import check_output_folder
from ..fdst.methods import METHODS
from ..fdst.presets import get_preset
from ..fdst.summary import format_summary
from .document import Document

__all__ = ["paper", "RUNS", "QUICK"]


@dataclass(frozen=True)
class PaperRun:
    """One run of the report: ``key`` (its folder under runs/), the preset and the overrides."""
    key: str
    preset: str
    overrides: dict
    figures: str


RUNS = tuple([PaperRun(f"fig10/{m}", "method-comparison", {"petals": {"A1": {"method": m}}}, "10")
              for m in METHODS] + [
    PaperRun("elastic-hinge", "elastic-hinge", {}, "11-15"),
    PaperRun("servo", "servo", {}, "11-15"),
    PaperRun("strategy-a1", "strategy-a1", {}, "16-23"),
    PaperRun("strategy-a1a5", "strategy-a1a5", {}, "16-23"),
    PaperRun("strategy-a1a3a5a7", "strategy-a1a3a5a7", {}, "16-23"),
])

#: the quick form: every run this long on this mesh (hinge points stay nodes: center_n % 4 == 0)
QUICK = {"t_end": 0.3, "mesh": {"center_n": 4, "center_n_radial": 2, "center_grading": 1.0,
                                "petal_n_radial": 2, "petal_n_circ": 4, "petal_grading": 1.0}}
#: what every report run writes: results and scenario, no VTU frames, no per-run plots
OUTPUT = {"vtu_every": 0, "plots": False}
#: the step-size check: (preset, window [s]) run at the preset's step and at half of it
STEP_CHECKS = (("elastic-hinge", 0.3), ("servo", 1.0))


def scenario_of(run: PaperRun, quick: bool):
    sc = get_preset(run.preset)
    over = {"output": OUTPUT, **run.overrides}
    if run.overrides:
        over["name"] = f"{sc.name} ({run.key.split('/')[-1]})"
    if quick:
        over = {**over, "mesh": QUICK["mesh"], "simulation": {"t_end": min(QUICK["t_end"], sc.simulation.t_end)}}
    return sc.updated(over)


def _reusable(folder: Path, sc) -> bool:
    from ..io.netcdf import open_results
    nc = folder / "results.nc"
    if not nc.exists():
        return False
    try:
        ds = open_results(nc)
    except Exception:                                    # a torn file: run it again
        return False
    try:                 # compared as scenarios: a field added since then takes its default
        same = (type(sc).from_toml(ds.attrs.get("scenario", "")).to_dict() == sc.to_dict()
                and ds.attrs.get("status") == "completed")
    except InputError:
        same = False
    ds.close()
    return same


def _say(progress, msg):
    if progress:
        (progress if callable(progress) else print)(msg)


def run_all(out: Path, quick: bool, force: bool, progress=None) -> tuple[dict, list]:
    """Run (or reuse) every run of :data:`RUNS` into ``out/runs``; ``({key: Dataset}, records)``."""
    from ..fdst.run import run
    from ..io.netcdf import open_results
    runs, records = {}, []
    for r in RUNS:
        sc = scenario_of(r, quick)
        folder = out / "runs" / r.key
        reused = not force and _reusable(folder, sc)
        t0 = time.perf_counter()
        if reused:
            ds = open_results(folder / "results.nc").load()
            _say(progress, f"  {r.key}: reused the completed run in {folder}")
        else:
            _say(progress, f"  {r.key}: running {sc.name} ({sc.summary()})")
            if folder.exists():
                shutil.rmtree(folder)
            folder.parent.mkdir(parents=True, exist_ok=True)
            ds = run(sc, folder, progress=False, force=True)
        a = ds.attrs
        rec = dict(key=r.key, preset=r.preset, figures=r.figures, name=sc.name, status=str(a.get("status")),
                   stop_reason=str(a.get("stop_reason", "")), steps=int(a.get("n_steps", 0)),
                   newton=int(a.get("n_newton", 0)), wall_s=float(a.get("wall_time", math.nan)),
                   reused=reused, t_end=sc.simulation.t_end, dt=sc.simulation.dt, scenario=sc.to_toml(),
                   summary=format_summary(ds)[1:])
        records.append(rec)
        _say(progress, f"  {r.key}: {rec['status']}, {rec['steps']} steps, {rec['wall_s']:.0f} s wall"
             + (" (earlier)" if reused else f" ({time.perf_counter() - t0:.0f} s now)"))
        runs[r.key] = ds
    return runs, records


def convergence_study(quick: bool, progress=None) -> tuple[list, float]:
    """The mesh-convergence rows of ``petalsim verify`` (static studies and the deployed
    telescope's frequencies; on the quick mesh at two levels when ``quick``) and the step-size
    rows of :data:`STEP_CHECKS`; ``(rows, wall seconds)``."""
    from ..fdst.scenario import Scenario
    from ..fdst import convergence as cv
    t0 = time.perf_counter()
    base = Scenario().updated({"mesh": QUICK["mesh"]}) if quick else Scenario()
    levels = (1, 2) if quick else (1, 2, 4)
    _say(progress, "  mesh convergence: clamped petal, center mirror on its hub, deployed telescope")
    rows = cv.clamped_petal(base, levels) + cv.center_on_hub(base, levels) + \
        cv.deployed_modes(base, (1, 2), supports=("center-fixed",))
    for name, window in STEP_CHECKS:
        window = min(window, 0.05) if quick else window
        pre = get_preset(name)
        mesh = {"mesh": QUICK["mesh"]} if quick else {}
        vals = []
        for factor in (1.0, 0.5):
            _say(progress, f"  step-size check: {name}, first {window:g} s at dt x {factor:g}")
            sc = pre.updated({**mesh, "simulation": {"t_end": window, "dt": pre.simulation.dt * factor},
                              "output": {**OUTPUT, "every": max(1, int(round(10 / factor)))}})
            vals.append(cv.telescope_peaks(sc))
        if all(v["status"] == "completed" for v in vals):
            rows += [cv.StepRow(f"{name} (first {window:g} s, dt {pre.simulation.dt * 1e3:g} ms)", q, "m",
                                vals[0][k], vals[1][k]) for k, q in cv.PEAKS]
    return rows, time.perf_counter() - t0


def paper(out, *, quick: bool = False, force: bool = False, progress=None) -> dict:
    """Run the paper's simulations and write the report into ``out`` (see module doc). Returns
    ``{"html", "md", "json": paths, "runs": {key: Dataset}, "wall_s": seconds}``."""
    from .figures import FIGURES
    from .statements import compare, estimates_table
    out = Path(out)
    check_output_folder(out, force=force, field="--out", resumable="runs", hint="add --force")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    _say(progress, f"petalsim paper{' --quick' if quick else ''}: {len(RUNS)} runs -> {out}/")
    runs, records = run_all(out, quick, force, progress)
    failed = [r for r in records if r["status"] != "completed"]
    t_runs = time.perf_counter() - t0
    rows, t_conv = convergence_study(quick, progress)
    _say(progress, "  estimates, figures and the report")
    est_sc = scenario_of(RUNS[3], quick)                     # the elastic-hinge run's scenario
    est = estimates_table(est_sc, runs)
    statements = compare(runs, est)
    figdir = out / "figures"
    figdir.mkdir(exist_ok=True)
    figures = []
    for num, fn, caption in FIGURES:
        fig = fn(runs)
        path = figdir / f"fig{num}.png"
        fig.savefig(path, dpi=100)
        figures.append((f"figures/fig{num}.png", caption))
    wall = time.perf_counter() - t0
    doc = _document(quick, records, statements, est, rows, figures, wall, t_runs, t_conv)
    md, html = doc.write(out)
    payload = {"petalsim_version": __version__, "quick": quick, "wall_s": wall, "runs_wall_s": t_runs,
               "convergence_wall_s": t_conv, "runs": [{k: v for k, v in r.items() if k != "scenario"} for r in records],
               "statements": [s.as_dict() for s in statements], "estimates": est["values"],
               "convergence": [dict(r.as_dict(), kind=type(r).__name__) for r in rows]}
    (out / "paper.json").write_text(json.dumps(payload, indent=1, default=float))
    _say(progress, f"petalsim paper: wrote {html} and {md} ({wall:.0f} s"
         + (f"; {len(failed)} runs did not complete: {', '.join(r['key'] for r in failed)}" if failed else "") + ")")
    return {"html": html, "md": md, "json": out / "paper.json", "runs": runs, "wall_s": wall,
            "failed": [r["key"] for r in failed]}


def _fmt_s(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.1f} min"


def _document(quick, records, statements, est, rows, figures, wall, t_runs, t_conv) -> Document:
    from ..fdst.convergence import MESH_HEADER, STEP_HEADER, table_cells
    from .statements import HEADER
    doc = Document("petalsim: the flower-like deployable space telescope of You, Liang, Yu & Wen (2021), reproduced")
    stamp = time.strftime("%Y-%m-%d %H:%M", time.localtime())
    computed = sum(r["wall_s"] for r in records)
    reused = sum(r["reused"] for r in records)
    doc.para(f"petalsim {__version__}, {stamp}. Reference: You, Liang, Yu & Wen, *Dynamics of a "
             "flower-like deployable space telescope with flexible laminated mirrors* (Chinese Journal "
             "of Aeronautics, 2021). The model's parameters and assumptions: `docs/model.md` of the "
             f"petalsim repository. This report took {_fmt_s(wall)} on this machine (runs "
             f"{_fmt_s(t_runs)}, convergence and step checks {_fmt_s(t_conv)})"
             + (f"; {reused} of its {len(records)} runs were reused from an earlier invocation, and the "
                f"eight runs took {_fmt_s(computed)} when computed (the Runs table)" if reused else "") + ".")
    if quick:
        doc.para("**Quick form (`--quick`)**: every run is 0.3 s long on a coarse mesh (a smoke test "
                 "of the whole pipeline). Its numbers are not converged and are not the paper's "
                 "comparison: run `petalsim paper --out DIR` for those.")
    bad = [r for r in records if r["status"] != "completed"]
    if bad:
        doc.para("**Runs that did not complete** (their figures end where they stopped): " + "; ".join(
            f"{r['key']}: {r['status']} ({r['stop_reason']})" for r in bad))
    doc.heading("The paper's statements and petalsim's numbers")
    doc.table(HEADER, [s.cells() for s in statements], id="statements")
    doc.heading("What decides the petal's deformation: estimates beside the simulation")
    doc.para(est["text"])
    doc.table(["quantity", "value"], est["rows"], id="estimates")
    doc.heading("Figures 10 to 23")
    for path, caption in figures:
        doc.figure(path, caption)
    doc.heading("Convergence")
    mesh, step = table_cells(rows)
    doc.para("Mesh convergence (the studies of `petalsim verify`: nested meshes, every count doubled, "
             "Richardson extrapolation where three levels exist" + ("; on the quick mesh" if quick else "")
             + ") and the step-size check (the report's presets at their step and at half of it, over "
             "a window holding the peaks).")
    doc.table(list(MESH_HEADER), mesh, id="mesh-convergence")
    if step:
        doc.table(list(STEP_HEADER), step, id="step-size")
    doc.heading("Runs")
    doc.table(["run", "paper figures", "scenario", "status", "simulated", "steps", "Newton / step", "wall time"],
              [[r["key"], r["figures"], r["name"], r["status"], f"{r['t_end']:g} s at dt {r['dt'] * 1e3:g} ms",
                r["steps"], f"{r['newton'] / max(r['steps'], 1):.2f}",
                _fmt_s(r["wall_s"]) + (" (earlier run, reused)" if r["reused"] else "")] for r in records],
              id="runs")
    for r in records:
        doc.code("\n".join(r["summary"]), f"summary of {r['key']} (as petalsim run prints it)")
        doc.code(r["scenario"], f"scenario of {r['key']}")
    return doc
