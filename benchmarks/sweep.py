"""Sweep throughput: points per minute of a small sweep with 1 and 2 local Dask workers.

    python benchmarks/sweep.py [--points N] [--real]

Each point is a coarse 0.1 s elastic-hinge run (center 4 x 1, petals 1 x 4 elements), or with
``--real`` a 0.3 s elastic-hinge run on the default (converged) mesh; every point is computed
afresh (force). The figure includes starting the local cluster and each worker process's first
run (imports, compiled kernels loaded from the cache).
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


def real_sweep_dict(n):
    return {"base": "elastic-hinge", "metrics": ["q0_deformation_peak", "settling_time"],
            "set": {"simulation.t_end": "0.3 s", "output.vtu_every": 0, "output.plots": False},
            "axes": {"elastic.stiffness": {"start": 20.0, "stop": 40.0, "num": n}}}


def sweep_dict(n):
    return {"base": "elastic-hinge",
            "metrics": ["q0_deformation_peak", "settling_time"],
            "set": {"mesh.center_n": 4, "mesh.center_n_radial": 1, "mesh.petal_n_radial": 1,
                    "mesh.petal_n_circ": 4, "simulation.t_end": "0.1 s", "simulation.dt": "1 ms",
                    "output.every": 5},
            "axes": {"elastic.stiffness": {"start": 20.0, "stop": 40.0, "num": n}}}


def main():
    import petalsim as ps
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=8)
    ap.add_argument("--real", action="store_true", help="default-mesh points (0.3 s elastic hinge)")
    args = ap.parse_args()
    make = real_sweep_dict if args.real else sweep_dict
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            t0 = time.perf_counter()
            ds = ps.sweep(make(args.points), Path(tmp) / f"w{workers}", workers=workers, force=True)
            wall = time.perf_counter() - t0
            print(f"{workers} worker(s): {ds.attrs['n_completed']}/{ds.attrs['n_points']} points in "
                  f"{wall:.1f} s wall = {60.0 * ds.attrs['n_points'] / wall:.1f} points per minute",
                  flush=True)


if __name__ == "__main__":
    main()
