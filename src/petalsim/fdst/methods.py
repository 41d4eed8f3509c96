"""The paper's method comparison (its Fig. 10): one scenario run with a petal as the nonlinear
ANCF shell, as the ANCF flat plate and by the hybrid coordinate method, and the Q0 deformation of
each on one figure.

Workflow::

    from petalsim.fdst.methods import compare, plot_q0_by_method
    runs = compare("method-comparison", out="fig10")       # {method: results Dataset}
    plot_q0_by_method(runs, "fig10/q0_by_method.png")      # compare() with out= writes it too
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from .inputs import resolve_scenario
from .names import PETALS

#: the methods a petal can be built with (``petals.Ak.method``)
METHODS = ("ancf-shell", "ancf-plate", "hcm")
LABELS = {"ancf-shell": "ANCF shell (curved)", "ancf-plate": "ANCF plate (flat)",
          "hcm": "hybrid coordinate method"}


def compare(scenario="method-comparison", methods=METHODS, *, petal: str = "A1", t_end=None,
            out=None, force: bool = False, progress=False) -> dict:
    """Run ``scenario`` once per method of ``petal`` (the others keep theirs). Returns
    ``{method: Dataset}``; with ``out`` each run is written to ``out/<method>/`` and the figure to
    ``out/q0_by_method.png``."""
    from .run import run              # (loaded when a comparison runs: the model and solvers)
    if petal not in PETALS:
        raise InputError(f"petal: must be one of {', '.join(PETALS)}, got {petal!r}")
    bad = [m for m in methods if m not in METHODS]
    if bad or not methods:
        raise InputError(f"methods: each must be one of {', '.join(METHODS)}, got {list(methods)!r}")
    sc = resolve_scenario(scenario, t_end)
    folder = None if out is None else Path(out)
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
    runs = {}
    for m in methods:
        s = sc.updated({"petals": {petal: {"method": m}}, "name": f"{sc.name} ({m})"})
        runs[m] = run(s, None if folder is None else folder / m, force=force, progress=progress)
    if folder is not None:
        plot_q0_by_method(runs, folder / "q0_by_method.png", petal=petal)
    return runs


def plot_q0_by_method(runs: dict, path, petal: str = "A1") -> Path:
    """Q0 deformation of ``petal`` [mm] over time [s], one line per method, written to ``path``."""
    q0_by_method_figure(runs, petal).savefig(path, dpi=110)
    return Path(path)


def q0_by_method_figure(runs: dict, petal: str = "A1"):
    """The figure of :func:`plot_q0_by_method` (``runs``: ``{method: Dataset}``)."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for m, ds in runs.items():
        q = np.asarray(ds["q0_deformation"].sel(petal=petal).values, float)
        ax.plot(ds["time"].values, q * 1e3, lw=1.1, label=LABELS.get(m, m))
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"Q0 deformation of {petal} [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle("Deformation of Q0 by three methods (paper Fig. 10)", fontsize=10)
    return fig
