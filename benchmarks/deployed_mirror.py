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
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from petalsim.fdst.presets import get_preset
from petalsim.fdst.refine import refine
from petalsim.fdst.model import build_model
from petalsim.fdst.modes import configuration, modes_at_opening
from petalsim.mbs.modes import linearized_matrices
from petalsim.verify.convergence import richardson


def deployed(sc, count=8):
    model = build_model(sc.updated({"support": "center-fixed"}))
    st = modes_at_opening(model, None, count)
    problem = model.system.compile()
    q = configuration(model, problem, np.asarray(model.fold_angles, float))
    for f in problem.latches:
        f.lock.active = True
    K, M, G = linearized_matrices(problem, 1e6, q)
    n, m = K.shape[0], G.shape[0]
    A = sp.bmat([[K, G.T], [G, None]], format="csc")
    lu = spla.splu(A)
    sysm, geo = model.system, model.geometry
    out = []
    for body, node in ((model.petals[0], geo.q0_node(0)), (model.center, geo.jq0_node(0))):
        sl = sysm.coordinate_slice(body)
        dof = sl.start + 9 * node + 2             # position z of the node (r, r_u, r_v: 9 coordinates)
        rhs = np.zeros(n + m)
        rhs[dof] = 1.0
        out.append(lu.solve(rhs)[dof])
    return st.frequency, np.array(out), model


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
        f, w, model = deployed(refine(sc, k))
        n_el = sum(e.n_elements for e in model.elements.values()) if hasattr(next(iter(model.elements.values())), "n_elements") else -1
        rows.append(np.concatenate([f, w]))
        print(f"level {k}: {time.perf_counter() - t0:.1f} s, f = {np.array2string(f, precision=4)} Hz, "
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
