"""Cost of the optics and the modal analysis on a telescope run.

    python benchmarks/optics_modes.py [--t-end 10] [--preset all-petals] [--json FILE]

Runs the preset three times through ``petalsim.fdst.run.run_scenario`` (no files): optics and
modes off; optics on (Zernike terms, Marechal Strehl, co-phasing at every deployed output) with
the FFT point-spread function and the modes every 0.5 s (12 modes); and off again (the machine
is shared: the two "off" runs bracket the "on" one). Prints wall times and the overhead against
the mean of the two "off" runs, and the time spent in the modal analyses.
"""
from __future__ import annotations

import argparse
import json
import time

from petalsim.fdst.presets import get_preset
from petalsim.fdst.stream import run_scenario


def one(sc):
    t0 = time.perf_counter()
    s = run_scenario(sc)
    return time.perf_counter() - t0, s


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="all-petals")
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--json", metavar="FILE")
    a = ap.parse_args(argv)
    base = get_preset(a.preset).updated({"simulation": {"t_end": a.t_end}})
    off = base.updated({"optics": {"enabled": False}, "modes": {"every": 0.0}})
    on = base.updated({"optics": {"enabled": True, "psf": True}, "modes": {"every": 0.5, "count": 12}})
    w_off1, _ = one(off)
    w_on, s_on = one(on)
    w_off2, _ = one(off)
    ref = 0.5 * (w_off1 + w_off2)
    out = {"preset": a.preset, "t_end": a.t_end, "wall_off": [w_off1, w_off2], "wall_on": w_on,
           "overhead": w_on / ref - 1.0, "modal_seconds": s_on.modal_seconds,
           "modal_analyses": int(a.t_end / 0.5) + 1}
    print(f"{a.preset}, {a.t_end:g} s: off {w_off1:.1f} s / {w_off2:.1f} s, on {w_on:.1f} s "
          f"(+{100 * out['overhead']:.1f}%); modal analyses {out['modal_analyses']} in "
          f"{s_on.modal_seconds:.1f} s")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return out


if __name__ == "__main__":
    main()
