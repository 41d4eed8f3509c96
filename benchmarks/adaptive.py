"""Fixed against error-controlled steps on the telescope.

    python benchmarks/adaptive.py [--preset all-petals] [--t-end 10] [--tol 1e-6,1e-7] [--json FILE]

Runs the preset on the default mesh with fixed 1 ms steps and with ``simulation.step_control =
"adaptive"`` at each tolerance (outputs every 10 ms, no files), and prints for each: wall time,
steps, Newton iterations and factorizations per step, and the largest difference of A1's Q0
deformation from the fixed-step run on the shared 10 ms output grid, relative to its peak.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from petalsim.fdst.presets import get_preset
from petalsim.fdst.stream import run_scenario


def run(sc):
    q0, t = [], []

    def on(fr):
        t.append(fr.time)
        q0.append(float(fr.values["q0_deformation"][0]))
    t0 = time.perf_counter()
    s = run_scenario(sc, on_output=on)
    wall = time.perf_counter() - t0
    st = s.stats
    return {"status": s.status, "wall": wall, "steps": s.n_steps,
            "newton_per_step": st.get("n_newton", 0) / max(1, s.n_steps),
            "factorizations_per_step": st.get("n_factorizations", 0) / max(1, s.n_steps),
            "rejected": st.get("n_rejected", 0) + st.get("n_rejected_error", 0),
            "_t": np.round(np.array(t), 9), "_q0": np.array(q0)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="all-petals")
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--tol", default="1e-6,1e-7")
    ap.add_argument("--json", metavar="FILE")
    a = ap.parse_args(argv)
    base = get_preset(a.preset).updated({"simulation": {"t_end": a.t_end},
                                         "output": {"vtu_every": 0, "plots": False, "every": 10},
                                         "optics": {"enabled": False}})
    cases = {"fixed 1 ms": base}
    for tol in a.tol.split(","):
        cases[f"adaptive {tol}"] = base.updated({"simulation": {"step_control": "adaptive", "tolerance": float(tol)}})
    out = {"preset": a.preset, "t_end": a.t_end, "runs": {}}
    ref = None
    for name, sc in cases.items():
        r = run(sc)
        if ref is None:
            ref = r
        common, ia, ib = np.intersect1d(ref["_t"], r["_t"], return_indices=True)
        peak = np.abs(ref["_q0"]).max()
        r["q0_peak"] = float(np.abs(r["_q0"]).max())
        r["q0_max_diff_rel"] = float(np.abs(ref["_q0"][ia] - r["_q0"][ib]).max() / peak)
        out["runs"][name] = {k: v for k, v in r.items() if not k.startswith("_")}
        print(f"{name:16s} {r['status']}: {r['wall']:7.1f} s wall, {r['steps']:6d} steps, "
              f"{r['newton_per_step']:.2f} Newton and {r['factorizations_per_step']:.3f} factorizations "
              f"per step, {r['rejected']} rejected; peak Q0 {r['q0_peak'] * 1e6:.3f} um, "
              f"max |dQ0| {100 * r['q0_max_diff_rel']:.2f}% of the peak", flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return out


if __name__ == "__main__":
    main()
