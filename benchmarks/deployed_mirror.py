"""The deployed mirror's stiffness under mesh refinement: hub clamped, hinges locked, at rest.

For each mesh (nested refinements k of a scenario's mesh, :func:`petalsim.fdst.refine.refine`)
prints the eight lowest frequencies and the deflection along z under 1 N at Q0 (A1's rim
midpoint) and at JQ0 (the center mirror's edge midpoint at A1), with the observed order and the
Richardson estimate from three nested levels.

    python benchmarks/deployed_mirror.py [--levels 1 2 4] [--set mesh.hinge_grading=4]
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from petalsim.fdst.deployed import deployed_stiffness
from petalsim.fdst.presets import get_preset
from petalsim.fdst.refine import refine
from petalsim.fdst.convergence import richardson


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="all-petals")
    ap.add_argument("--levels", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    a = ap.parse_args(argv)
    sc = get_preset(a.preset)
    over = {}
    for kv in a.set:
        key, val = kv.split("=")
        d = over
        parts = key.split(".")
        for p in parts[:-1]:
            d = d.setdefault(p, {})
        d[parts[-1]] = float(val) if any(c in val for c in ".e") else int(val)
    if over:
        sc = sc.updated(over)
    rows = []
    for k in a.levels:
        t0 = time.perf_counter()
        d = deployed_stiffness(refine(sc, k))
        f, w = d.frequency, (d.q0_deflection, d.jq0_deflection)
        rows.append(np.concatenate([f, w]))
        print(f"level {k} ({d.n_elements} elements): {time.perf_counter() - t0:.1f} s, f = {np.array2string(f, precision=4)} Hz, "
              f"Q0 {w[0] * 1e3:.5f} mm/N, JQ0 {w[1] * 1e3:.6f} mm/N", flush=True)
    if len(rows) >= 3:
        names = [f"f{i + 1}" for i in range(len(rows[0]) - 2)] + ["Q0 1 N", "JQ0 1 N"]
        print("quantity  " + "  ".join(f"L{k}" for k in a.levels[:3]) + "  order  estimate  L1 err  L2 err")
        for j, nm in enumerate(names):
            v = [r[j] for r in rows[:3]]
            p, est = richardson(*v)
            print(f"{nm:8s} " + " ".join(f"{x:.6g}" for x in v) +
                  f"  {p:.2f}  {est:.6g}  {100 * (v[0] - est) / est:+.2f}%  {100 * (v[1] - est) / est:+.2f}%")


if __name__ == "__main__":
    sys.exit(main())
