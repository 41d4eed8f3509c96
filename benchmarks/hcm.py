"""The hybrid coordinate method against the ANCF shell on the telescope.

    python benchmarks/hcm.py [--preset all-petals] [--t-end 10] [--modes 12] [--only ancf,hcm,hcm-all] [--json FILE]

Runs the preset through ``petalsim.fdst.run.run_scenario`` (no files) three ways: every
sub-mirror as the nonlinear ANCF shell on the default mesh (``ancf``); every petal as a
hybrid-coordinate body (``petals.Ak.method = "hcm"``) whose modes come from a twice finer petal
mesh, the center an ANCF shell on the default mesh (``hcm``); and every sub-mirror, the center
too (``center.method = "hcm"``), as a hybrid-coordinate body with modes from the twice finer
mesh (``hcm-all``), or from the default mesh itself (``hcm-all-default``, on request). Prints the wall time of each and the peak Q0 and JQ0 deformation and
sub-mirror surface RMS of each.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from petalsim.fdst.names import PETALS
from petalsim.fdst.presets import get_preset
from petalsim.fdst.stream import run_scenario


def peaks(sc):
    got = {"q0": 0.0, "jq0": 0.0, "rms": 0.0}

    def on_output(frame):
        v = frame.values
        got["q0"] = max(got["q0"], float(np.abs(v["q0_deformation"]).max()))
        got["jq0"] = max(got["jq0"], float(np.abs(v["jq0_deformation"]).max()))
        got["rms"] = max(got["rms"], float(np.nanmax(v["surface_rms"])))

    t0 = time.perf_counter()
    s = run_scenario(sc, on_output=on_output)
    got["wall"] = time.perf_counter() - t0
    got["status"] = s.status
    got["steps"] = s.n_steps
    return got


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="all-petals")
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--modes", type=int, default=12)
    ap.add_argument("--only", default="ancf,hcm,hcm-all", help="comma-separated: ancf, hcm, hcm-all, hcm-all-default")
    ap.add_argument("--json", metavar="FILE")
    a = ap.parse_args(argv)
    base = get_preset(a.preset).updated({"simulation": {"t_end": a.t_end}, "optics": {"enabled": False}})
    m = base.mesh
    hcm = base.updated({"petals": {n: {"method": "hcm"} for n in PETALS}, "hcm": {"n_modes": a.modes},
                        "mesh": {"petal_n_radial": 2 * m.petal_n_radial, "petal_n_circ": 2 * m.petal_n_circ}})
    fine_center = {"center_n": 2 * m.center_n, "center_n_radial": 2 * m.center_n_radial}
    hcm_all = hcm.updated({"center": {"method": "hcm"}, "mesh": fine_center})
    hcm_all_default = base.updated({"center": {"method": "hcm"}, "hcm": {"n_modes": a.modes},
                                    "petals": {n: {"method": "hcm"} for n in PETALS}})
    out = {"preset": a.preset, "t_end": a.t_end, "n_modes": a.modes}
    for k, sc in (("ancf", base), ("hcm", hcm), ("hcm-all", hcm_all), ("hcm-all-default", hcm_all_default)):
        if k in a.only.split(","):
            out[k] = peaks(sc)
    for k in [k for k in ("ancf", "hcm", "hcm-all", "hcm-all-default") if k in out]:
        r = out[k]
        print(f"{k:15s} {r['status']}: {r['wall']:7.1f} s wall, {r['steps']} steps; peak Q0 "
              f"{r['q0'] * 1e6:.2f} um, JQ0 {r['jq0'] * 1e6:.3f} um, surface RMS {r['rms'] * 1e6:.3f} um")
    for k in [k for k in ("hcm", "hcm-all", "hcm-all-default") if k in out and "ancf" in out]:
        print(f"{k}: speed-up {out['ancf']['wall'] / out[k]['wall']:.2f}x; "
              + "; ".join(f"{q} {100 * (out[k][q] / out['ancf'][q] - 1):+.2f}%" for q in ("q0", "jq0", "rms")))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return out


if __name__ == "__main__":
    main()
