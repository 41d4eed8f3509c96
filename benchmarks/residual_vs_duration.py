"""The vibration a servo deployment leaves, against the duration of its law.

For each duration T of the cycloidal law, runs a preset (fixed steps, optics off) to T + 1.5 s
and prints the mechanical energy left (mean over T + 0.5 .. T + 1.5 s: it does not beat), the
RMS and the peak of A1's Q0 deformation; one JSON line per duration, also appended to
``results/residual_vs_duration.jsonl``. The energy follows sin^2(pi f T) of the excited modes
(docs/model.md, Residual vibration): its sensitivity to T is its sensitivity to the frequencies.

    python benchmarks/residual_vs_duration.py [--preset servo] [--refine 1] [--dt 0.002] \
        [--law cycloidal] [--shaper zvd --shaper-frequency 4.3] --durations 5.55 5.6083 5.6667
"""
from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np

from petalsim.fdst.presets import get_preset
from petalsim.fdst.refine import refine
from petalsim.fdst.run import run_scenario

RESULTS = pathlib.Path(__file__).parent / "results" / "residual_vs_duration.jsonl"


def residual(sc, t0: float, t1: float) -> dict:
    """Run ``sc`` and return the mean energy [J] and Q0 RMS [m] over [t0, t1], the peak Q0 [m]."""
    t, energy, q0 = [], [], []

    def on_output(frame):
        t.append(frame.time)
        energy.append(float(frame.values["energy"]))
        q0.append(float(np.asarray(frame.values["q0_deformation"])[0]))

    wall = time.perf_counter()
    res = run_scenario(sc, on_output=on_output)
    wall = time.perf_counter() - wall
    t, energy, q0 = map(np.asarray, (t, energy, q0))
    window = (t >= t0) & (t <= t1)
    return dict(E=float(energy[window].mean()), q0rms=float(np.sqrt((q0[window] ** 2).mean())),
                q0peak=float(np.abs(q0).max()), wall=wall, status=res.status)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="servo")
    ap.add_argument("--refine", type=int, default=1)
    ap.add_argument("--dt", type=float, default=0.002)
    ap.add_argument("--durations", type=float, nargs="+", default=[5.55, 5.6083, 5.6667, 5.725, 5.7833])
    ap.add_argument("--law", default="cycloidal", help="servo.law")
    ap.add_argument("--shaper", default="none", help="servo.shaper")
    ap.add_argument("--shaper-frequency", type=float, default=4.0, help="servo.shaper_frequency [Hz]")
    a = ap.parse_args(argv)
    servo = {"law": a.law, "shaper": a.shaper, "shaper_frequency": a.shaper_frequency}
    base = refine(get_preset(a.preset).updated({"simulation": {"dt": a.dt}, "optics": {"enabled": False},
                                                 "output": {"vtu_every": 0, "plots": False},
                                                 "servo": servo}), a.refine)
    for T in a.durations:
        sc = base.updated({"servo": {"duration": T}, "simulation": {"t_end": T + 1.5}})
        row = dict(residual(sc, T + 0.5, T + 1.5), T=T, level=a.refine, preset=a.preset, dt=a.dt, **servo)
        print(json.dumps(row), flush=True)
        with RESULTS.open("a") as fh:
            fh.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
