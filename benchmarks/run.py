"""petalsim benchmarks: kernel, plate, telescope, scaling.

Usage::

    python benchmarks/run.py [--quick] [--only kernel,plate,telescope,scaling] [--exudyn]

Prints one table per benchmark and writes ``benchmarks/results/<name>.json`` (``<name>_quick.json``
with ``--quick``, so a smoke test never overwrites the full figures).

- kernel: :mod:`benchmarks.kernel` (internal forces and force + tangent of the thin-shell element,
  elements per second, 1e2..1e5 elements).
- plate: the side-by-side plate of ``plate_vs_exudyn.py`` (1 m x 1 m aluminium plate, clamped,
  1 N/m edge load, rho_inf 0.9, dt 1 ms, 1 s) at n = 4, 8, 16, 32: wall time, per step, per
  coordinate, Newton iterations and factorizations per step, next to the recorded Exudyn and
  Chrono figures (measured on this kind of machine, one thread) and, with
  ``--exudyn``, Exudyn run here side by side (n = 4, 8, 16).
- telescope: the F-DST presets through :func:`petalsim.fdst.run.run_scenario` (output every
  10 ms, no VTU files), 10 s simulated, default mesh: all eight petals deploying by servo at the
  preset step (1 ms), at :data:`FAST_DT` (its check at half the step), with adaptive steps
  (tolerance 1e-6), with every sub-mirror by hybrid coordinates at 1 ms, and as ``petalsim run
  --fast`` (hybrid coordinates, adaptive steps at
  :data:`~petalsim.fdst.presets.FAST_TOLERANCE`); one petal by elastic hinge at 1 ms, adaptive at
  the tolerances :data:`ELASTIC_TOLERANCES`, and ``--fast``. Wall time, steps,
  Newton iterations and factorizations per step, real-time factor, and each case's peak Q0 and
  Q0 history against the fixed 1 ms ANCF run of its preset.
- scaling: the plate at growing n up to ~1e5 coordinates, its load raised smoothly over
  :data:`RAMP` (the sudden load's start transient, step cuts at fine meshes, is not what this
  measures), cost per step over a window of steps after the start (residuals, solves and the
  factorizations that fall in it) and the exponent of a least-squares fit ``cost ~ N^p``.

``--quick`` (CI smoke test, a couple of minutes): kernel at 1e2 and 1e3 elements, plates n = 4
and 8 for 0.1 s, the telescope runs for 0.05 s, scaling up to n = 24. No timing is asserted.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import kernel as kernel_bench          # noqa: E402
import plate_vs_exudyn as plate_bench  # noqa: E402

RESULTS = HERE / "results"
#: the recorded peer figures [ms per step] at n = 4, 8, 16, 32 (one thread, this kind of machine)
EXUDYN_MS = {4: 8.7, 8: 41.0, 16: 216.0}
CHRONO_MS = {4: 1.2, 8: 5.4, 16: 33.0, 32: 315.0}
#: documented fast telescope setting (accuracy checked against dt = 1 ms in the telescope run)
FAST_DT = 2e-3
#: load ramp of the scaling plates [s]
RAMP = 0.05


def _meta(quick):
    return {"quick": quick, "commit": kernel_bench._git_commit(), "python": sys.version.split()[0],
            "numpy": np.__version__, "machine": platform.machine(), "cpu_count": os.cpu_count()}


def _write(name, quick, rec):
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{name}{'_quick' if quick else ''}.json"
    path.write_text(json.dumps(rec, indent=2, default=float) + "\n")
    print(f"wrote {path.relative_to(HERE.parent)}")


# ---------------------------------------------------------------------------------------- kernel
def bench_kernel(quick):
    rec = kernel_bench.run(quick=quick)
    _write("kernel", quick, rec)
    return rec


# ---------------------------------------------------------------------------------------- plate
def bench_plate(quick, with_exudyn=False):
    sizes = (4, 8) if quick else (4, 8, 16, 32)
    t_end = 0.1 if quick else 1.0
    plate_bench.run_petalsim(2, t_end=0.005, warm=False)          # compile the kernels
    rows = []
    for n in sizes:
        r = plate_bench.run_petalsim(n, t_end=t_end, warm=False)
        row = {k: v for k, v in r.items() if k not in ("t", "w")}
        if t_end >= 1.0:
            p1, t1, pm, tm = plate_bench.peaks(r["t"], r["w"])
            row.update(first_peak_mm=1e3 * p1, first_peak_t=t1, max_peak_mm=1e3 * pm, max_peak_t=tm)
        row["per_coordinate_us"] = 1e6 * r["per_step"] / r["n_coordinates"]
        row["exudyn_recorded_ms"] = EXUDYN_MS.get(n)
        row["chrono_recorded_ms"] = CHRONO_MS.get(n)
        if with_exudyn and n in EXUDYN_MS:
            ex = plate_bench.run_exudyn(n, t_end=t_end)
            if ex is not None:
                row["exudyn_here_ms"] = 1e3 * ex["per_step"]
                row["exudyn_here_wall"] = ex["wall"]
                row["ratio_vs_exudyn_here"] = r["wall"] / ex["wall"]
                m = min(len(r["w"]), len(ex["w"]))
                row["tip_difference"] = float(np.abs(r["w"][:m] - ex["w"][:m]).max() / np.abs(ex["w"][:m]).max())
        rows.append(row)
        print(f"  plate n={n}: {1e3 * r['per_step']:.3f} ms/step", flush=True)
    print(f"\nplate, {t_end:g} s at dt = 1 ms (petalsim vs the issue's Exudyn 1.13.6 and Chrono 10, ms/step)")
    print(f"{'n':>3s} {'coords':>7s} {'wall [s]':>9s} {'ms/step':>9s} {'us/coord':>9s} {'Newton/step':>11s} "
          f"{'fact/step':>9s} {'Exudyn':>8s} {'Chrono':>8s} {'Exudyn here':>11s}")
    for r in rows:
        ex = r.get("exudyn_here_ms")
        print(f"{r['n']:3d} {r['n_coordinates']:7d} {r['wall']:9.3f} {1e3 * r['per_step']:9.3f} "
              f"{r['per_coordinate_us']:9.3f} {r['newton_per_step']:11.2f} {r['factorizations_per_step']:9.3f} "
              f"{_fmt(r['exudyn_recorded_ms']):>8s} {_fmt(r['chrono_recorded_ms']):>8s} {_fmt(ex):>11s}")
    rec = {"benchmark": "plate", **_meta(quick), "t_end": t_end, "dt": plate_bench.DT,
           "description": plate_bench.__doc__.split("\n\n")[1], "results": rows}
    _write("plate", quick, rec)
    return rec


def _fmt(x):
    return "-" if x is None else f"{x:.3g}"


# ---------------------------------------------------------------------------------------- telescope
def _telescope_run(preset, t_end, dt=None, rho_inf=None, keep=False, label=None, overrides=None):
    from petalsim.fdst.presets import get_preset
    from petalsim.fdst.stream import run_scenario
    sim = {"t_end": t_end}
    if dt is not None:
        sim["dt"] = dt
    if rho_inf is not None:
        sim["rho_inf"] = rho_inf
    sc = get_preset(preset).updated({"simulation": sim, "output": {"vtu_every": 0, "every": 10}})
    if overrides:
        sc = sc.updated(overrides)
    dt = sc.simulation.dt
    every = max(1, int(round(0.01 / dt)))
    sc = sc.updated({"output": {"every": every}})
    frames = []

    def on(fr):
        if keep:
            frames.append((fr.time, fr.values["hinge_angle"].copy(), fr.values["q0_deformation"].copy()))

    t0 = time.perf_counter()
    s = run_scenario(sc, on_output=on)
    wall = time.perf_counter() - t0
    n = max(1, s.n_steps)
    out = {"preset": preset, "case": label or preset, "t_end": t_end, "dt": dt, "rho_inf": sc.simulation.rho_inf,
           "status": s.status, "steps": s.n_steps, "wall": wall, "real_time_factor": t_end / wall,
           "per_step_ms": 1e3 * wall / n, "newton_per_step": s.stats.get("n_newton", 0) / n,
           "factorizations_per_step": s.stats.get("n_factorizations", 0) / n}
    if keep:
        out["_frames"] = frames
    return out


def _compare(a, b):
    """Largest hinge-angle and Q0-deformation differences of run ``b`` against ``a`` on the
    output times they share (10 ms grid)."""
    ta = np.round(np.array([f[0] for f in a["_frames"]]), 9)
    tb = np.round(np.array([f[0] for f in b["_frames"]]), 9)
    common, ia, ib = np.intersect1d(ta, tb, return_indices=True)
    A1 = np.array([a["_frames"][i][1] for i in ia])
    B1 = np.array([b["_frames"][i][1] for i in ib])
    A2 = np.array([a["_frames"][i][2] for i in ia])
    B2 = np.array([b["_frames"][i][2] for i in ib])
    pa, pb = np.abs(A2).max(), np.abs(B2).max()
    return {"hinge_angle_max_diff_deg": float(np.degrees(np.abs(A1 - B1).max())),
            "q0_peak_rel_diff": float((pb - pa) / max(pa, 1e-300)),
            "q0_deformation_max_diff_m": float(np.abs(A2 - B2).max()),
            "q0_deformation_max_m": float(np.abs(A2).max()),
            "q0_deformation_rel_diff": float(np.abs(A2 - B2).max() / max(np.abs(A2).max(), 1e-300)),
            "compared_outputs": int(common.size)}


#: every sub-mirror by hybrid coordinates (modes of the default mesh): --fast's methods
def _all_hcm():
    from petalsim.fdst.presets import fast_overrides
    return {k: v for k, v in fast_overrides().items() if k in ("center", "petals")}


def _fast():
    """What ``petalsim run --fast`` sets (:func:`petalsim.fdst.presets.fast`)."""
    from petalsim.fdst.presets import fast_overrides
    return fast_overrides()


def _adaptive(tol):
    return {"simulation": {"step_control": "adaptive", "tolerance": tol}}


ADAPTIVE = _adaptive(1e-6)
#: the elastic hinge's error-controlled runs: the step tolerance against speed and accuracy
ELASTIC_TOLERANCES = (1e-6, 3e-6, 5e-6)


def bench_telescope(quick):
    """The F-DST runs; every case is compared with the fixed 1 ms ANCF run of its preset (hinge
    angles and Q0 deformations on the 10 ms output grid; the 2 ms run is that run's check at
    half the step)."""
    t_end = 0.05 if quick else 10.0
    _telescope_run("elastic-hinge", 0.002)                          # compile the kernels
    cases = [  # (label, preset, dt, overrides, reference label)
        ("all-petals", "all-petals", None, None, None),
        ("all-petals 2 ms", "all-petals", FAST_DT, None, "all-petals"),
        ("all-petals adaptive 1e-06", "all-petals", None, ADAPTIVE, "all-petals"),
        ("all-petals hcm", "all-petals", None, _all_hcm(), "all-petals"),
        ("all-petals --fast", "all-petals", None, _fast(), "all-petals"),
        ("elastic-hinge", "elastic-hinge", None, None, None),
        *((f"elastic-hinge adaptive {tol:g}", "elastic-hinge", None, _adaptive(tol), "elastic-hinge")
          for tol in ELASTIC_TOLERANCES),
        ("elastic-hinge --fast", "elastic-hinge", None, _fast(), "elastic-hinge"),
    ]
    runs = {}
    for label, preset, dt, overrides, ref in cases:
        r = _telescope_run(preset, t_end, dt=dt, keep=True, label=label, overrides=overrides)
        if ref is not None:
            r["accuracy_vs_1ms"] = _compare(runs[ref], r)
        runs[label] = r
        print(f"  {label}: {r['wall']:.2f} s", flush=True)
    from petalsim.solvers.linalg import resolve_linear_solver
    solver = resolve_linear_solver("auto")
    print(f"\ntelescope ({t_end:g} s simulated, default mesh, linear solver {solver})")
    print(f"{'case':30s} {'dt [ms]':>7s} {'status':>10s} {'steps':>6s} {'wall [s]':>9s} "
          f"{'ms/step':>8s} {'Newton/step':>11s} {'LU/step':>8s} {'RT factor':>9s} {'peak Q0 vs 1 ms':>15s}")
    for r in runs.values():
        acc = r.get("accuracy_vs_1ms")
        peak = f"{100 * acc['q0_peak_rel_diff']:+.2f}%" if acc else "-"
        print(f"{r['case']:30s} {1e3 * r['dt']:7.3g} {r['status']:>10s} {r['steps']:6d} {r['wall']:9.2f} "
              f"{r['per_step_ms']:8.2f} {r['newton_per_step']:11.2f} {r['factorizations_per_step']:8.3f} "
              f"{r['real_time_factor']:9.3f} {peak:>15s}")
    for r in runs.values():
        acc = r.get("accuracy_vs_1ms")
        if acc:
            print(f"{r['case']} against its fixed 1 ms ANCF run: peak Q0 {100 * acc['q0_peak_rel_diff']:+.2f}%, "
                  f"Q0 history within {acc['q0_deformation_max_diff_m']:.2e} m "
                  f"({100 * acc['q0_deformation_rel_diff']:.2f}% of the peak {acc['q0_deformation_max_m']:.2e} m), "
                  f"hinge angles within {acc['hinge_angle_max_diff_deg']:.2e} deg")
    for r in runs.values():
        r.pop("_frames", None)
    rec = {"benchmark": "telescope", **_meta(quick), "linear_solver": solver, "results": list(runs.values())}
    _write("telescope", quick, rec)
    return rec


# ---------------------------------------------------------------------------------------- scaling
def bench_scaling(quick):
    from petalsim.solvers.generalized_alpha import GeneralizedAlpha, Integrator, NewtonOptions
    sizes = (4, 8, 16, 24) if quick else (8, 16, 32, 64, 105)
    warm, window = (3, 5) if quick else (10, 20)
    plate_bench.run_petalsim(2, t_end=0.005, warm=False)
    rows = []
    for n in sizes:
        s, plate, el, mesh = plate_bench.build_petalsim(n, ramp=RAMP)
        t0 = time.perf_counter()
        model = s.compile()
        t_compile = time.perf_counter() - t0
        integ = Integrator(model, GeneralizedAlpha(plate_bench.RHO_INF), NewtonOptions())
        integ._record = lambda buf, st: None
        stamps = []                       # (time, factorizations, Newton iterations) after each step
        step = integ.step

        def timed_step(st, h):
            out = step(st, h)
            stamps.append((time.perf_counter(), integ.stats["n_factorizations"], integ.stats["n_newton"]))
            return out

        integ.step = timed_step
        dt = plate_bench.DT
        t0 = time.perf_counter()
        integ.run(model.q0, model.v0, (warm + window) * dt, dt)
        t_run = time.perf_counter() - t0
        a, b = stamps[-window - 1], stamps[-1]
        times = np.diff([x[0] for x in stamps[-window - 1:]])
        N = model.n + model.m
        row = {"n": n, "n_coordinates": N, "compile_s": t_compile, "run_s": t_run,
               "per_step_s": float(np.mean(times)), "median_step_s": float(np.median(times)),
               "factorizations": b[1] - a[1], "window": window, "newton_per_step": (b[2] - a[2]) / window,
               "factorization_s": integ.reuse.t_fact, "lu_nnz": integ.iteration.factors.nnz}
        rows.append(row)
        print(f"  scaling n={n}: N={N} {1e3 * row['per_step_s']:.2f} ms/step", flush=True)
        del s, model, integ
    N = np.array([r["n_coordinates"] for r in rows], float)
    c = np.array([r["per_step_s"] for r in rows])
    cm = np.array([r["median_step_s"] for r in rows])
    p = float(np.polyfit(np.log(N), np.log(c), 1)[0])
    pm = float(np.polyfit(np.log(N), np.log(cm), 1)[0])
    big = N >= 5e3
    p_big = float(np.polyfit(np.log(N[big]), np.log(c[big]), 1)[0]) if big.sum() >= 2 else None
    # per Newton iteration (a residual and a solve): the step's cost without the iteration count,
    # which the LU-reuse economics raise on large plates (a dear factorization is reused longer)
    ci = c / np.maximum([r["newton_per_step"] for r in rows], 1e-300)
    p_it = float(np.polyfit(np.log(N), np.log(ci), 1)[0])
    p_it_big = float(np.polyfit(np.log(N[big]), np.log(ci[big]), 1)[0]) if big.sum() >= 2 else None
    from petalsim.solvers.linalg import resolve_linear_solver
    solver = resolve_linear_solver("auto")
    print(f"\nscaling: cost per step (mean over {window} steps after {warm}; plate problem; linear solver {solver})")
    print(f"{'n':>4s} {'N':>8s} {'ms/step':>10s} {'median':>9s} {'Newton':>7s} {'fact':>5s} "
          f"{'LU [s]':>8s} {'nnz(LU)':>10s}")
    for r in rows:
        print(f"{r['n']:4d} {r['n_coordinates']:8d} {1e3 * r['per_step_s']:10.2f} {1e3 * r['median_step_s']:9.2f} "
              f"{r['newton_per_step']:7.2f} {r['factorizations']:5d} {r['factorization_s']:8.3f} {r['lu_nnz']:10d}")
    print(f"fitted exponent: cost ~ N^{p:.3f} (mean), N^{pm:.3f} (median steps)"
          + (f", N^{p_big:.3f} for N >= 5e3" if p_big is not None else ""))
    print(f"per Newton iteration: cost ~ N^{p_it:.3f}"
          + (f", N^{p_it_big:.3f} for N >= 5e3" if p_it_big is not None else ""))
    rec = {"benchmark": "scaling", **_meta(quick), "linear_solver": solver, "results": rows,
           "exponent_mean": p, "exponent_median": pm, "exponent_large": p_big,
           "exponent_per_iteration": p_it, "exponent_per_iteration_large": p_it_big}
    _write("scaling", quick, rec)
    return rec


BENCHES = {"kernel": bench_kernel, "plate": bench_plate, "telescope": bench_telescope,
           "scaling": bench_scaling}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="CI smoke test (a couple of minutes)")
    ap.add_argument("--only", default=",".join(BENCHES), help="comma-separated subset of " + ", ".join(BENCHES))
    ap.add_argument("--exudyn", action="store_true", help="plate: run Exudyn side by side (if installed)")
    args = ap.parse_args(argv)
    names = [s.strip() for s in args.only.split(",") if s.strip()]
    bad = [s for s in names if s not in BENCHES]
    if bad:
        ap.error(f"--only: unknown benchmark(s) {bad}; choose from {list(BENCHES)}")
    t0 = time.perf_counter()
    for name in names:
        print(f"=== {name}", flush=True)
        if name == "plate":
            bench_plate(args.quick, args.exudyn)
        else:
            BENCHES[name](args.quick)
    print(f"benchmarks done in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
