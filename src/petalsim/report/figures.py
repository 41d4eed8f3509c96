"""The paper's Figs. 10 to 23 drawn from petalsim's runs, in the paper's quantities and axes (mm,
degrees, seconds).

Each ``figNN(runs)`` takes the report's runs (``{key: results Dataset}``, keys of
:data:`petalsim.report.paper.RUNS`) and returns a matplotlib Figure; :data:`FIGURES` lists them
with their captions. matplotlib's object API only (no pyplot, no display).
"""
from __future__ import annotations

import numpy as np

from .. import units
from ..fdst.methods import METHODS, q0_by_method_figure

__all__ = ["FIGURES", "STRATEGIES", "DRIVES"]

#: (run key, label) of the paper's three deployment strategies and its two drives
STRATEGIES = (("strategy-a1", "A1"), ("strategy-a1a5", "A1 + A5"), ("strategy-a1a3a5a7", "A1 + A3 + A5 + A7"))
DRIVES = (("elastic-hinge", "elastic hinge"), ("servo", "servo motor"))

MM, DEG = 1.0 / units.parse_unit("mm")[0], 1.0 / units.parse_unit("deg")[0]


def _figure(rows: int = 1, height: float = 3.6):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(7.5, height * rows if rows > 1 else height), layout="constrained")
    axes = [fig.add_subplot(rows, 1, i + 1) for i in range(rows)]
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    return fig, axes


def _t(ds):
    return np.asarray(ds["time"].values, float)


def _v(ds, name, **sel):
    da = ds[name]
    if sel:
        da = da.sel(**sel)
    return np.asarray(da.values, float)


def fig10(runs):
    return q0_by_method_figure({m: runs[f"fig10/{m}"] for m in METHODS if f"fig10/{m}" in runs})


def _columns(ax, ds, values, labels, lw=0.9):
    """One line per column of ``values (n_time, k)`` of run ``ds``, labelled ``labels``."""
    for j, label in enumerate(labels):
        ax.plot(_t(ds), values[:, j], lw=lw, label=label)


def _lines(runs, cases, name, ylabel, scale, **sel):
    """One axis: variable ``name`` (selected by ``sel``) x ``scale`` of each ``(key, label)`` run."""
    fig, (ax,) = _figure()
    for key, label in cases:
        ds = runs[key]
        ax.plot(_t(ds), _v(ds, name, **sel) * scale, lw=0.9, label=label)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    return fig


def fig11(runs):
    return _lines(runs, DRIVES, "opening_radius", "opening radius [mm]", MM)


def _per_drive(runs, name, ylabel, scale, petal="A1"):
    fig, axes = _figure(2, 2.6)
    for ax, (key, label) in zip(axes, DRIVES):
        ds = runs[key]
        ax.plot(_t(ds), _v(ds, name, petal=petal) * scale, lw=0.9)
        ax.set_ylabel(ylabel)
        ax.set_title(label, fontsize=9)
    return fig


def fig12(runs):
    return _lines(runs, DRIVES, "opening_rate", "angular velocity of A1 [deg/s]", DEG, petal="A1")


def fig13(runs):
    return _per_drive(runs, "opening_accel", "angular acceleration [deg/s$^2$]", DEG)


def fig14(runs):
    return _per_drive(runs, "q0_deformation", "z-deformation of Q0 [mm]", MM)


def fig15(runs):
    return _per_drive(runs, "jq0_deformation", "z-deformation of JQ0 [mm]", MM)


def fig16(runs):
    fig, axes = _figure(2, 2.8)
    for key, label in STRATEGIES:
        ds = runs[key]
        axes[0].plot(_t(ds), _v(ds, "opening_angle", petal="A1") * DEG, label=label)
        axes[1].plot(_t(ds), _v(ds, "opening_radius") * MM, label=label)
    axes[0].set_ylabel("opening angle of A1 [deg]")
    axes[1].set_ylabel("opening radius [mm]")
    axes[0].legend(fontsize=8)
    return fig


def fig17(runs):
    fig, axes = _figure(3, 2.3)
    for ax, (key, label) in zip(axes, STRATEGIES):
        ds = runs[key]
        _columns(ax, ds, _v(ds, "center_force"), ["Fx", "Fy", "Fz"])
        ax.set_ylabel("force [N]")
        ax.set_title(f"{label}: mirror on the hub = resultant on the satellite body", fontsize=9)
    axes[0].legend(fontsize=8, ncol=3)
    return fig


def _displacements(runs, key, label):
    fig, axes = _figure(2, 2.8)
    ds = runs[key]
    for ax, name, what in zip(axes, ("mirror_center_displacement", "satellite_displacement"),
                              ("primary mirror center", "satellite body center")):
        _columns(ax, ds, _v(ds, name) * MM, "xyz")
        ax.set_ylabel("displacement [mm]")
        ax.set_title(f"{what} ({label} deploying)", fontsize=9)
    axes[0].legend(fontsize=8, ncol=3)
    return fig


def fig18(runs):
    return _displacements(runs, *STRATEGIES[0])


def fig19(runs):
    return _displacements(runs, *STRATEGIES[1])


def fig20(runs):
    return _displacements(runs, *STRATEGIES[2])


def fig21(runs):
    return _lines(runs, STRATEGIES, "pointing_deviation", "pointing angular deviation [deg]", DEG)


def fig22(runs):
    fig, axes = _figure(2, 2.8)
    for ax, name, what in zip(axes, ("mirror_center_displacement", "satellite_displacement"),
                              ("primary mirror center", "satellite body center")):
        for key, label in STRATEGIES:
            ds = runs[key]
            ax.plot(_t(ds), _v(ds, name, xyz="z") * MM, label=label)
        ax.set_ylabel("z-displacement [mm]")
        ax.set_title(what, fontsize=9)
    axes[0].legend(fontsize=8)
    return fig


def fig23(runs):
    fig, axes = _figure(3, 2.3)
    for ax, (key, label) in zip(axes, STRATEGIES):
        ds = runs[key]
        _columns(ax, ds, _v(ds, "hinge_z_displacement") * MM, [str(p) for p in ds["petal"].values], lw=0.8)
        ax.set_ylabel("z [mm]")
        ax.set_title(f"hinge joints, {label} deploying", fontsize=9)
    axes[0].legend(fontsize=7, ncol=8)
    return fig


#: (number, function, caption: the paper's caption and what petalsim plots)
FIGURES = (
    (10, fig10, "Fig. 10: Deformation of Q0 (A1's rim midpoint, against its hinge bracket's rigid "
                "motion) by three methods during deployment by the elastic hinge, center fixed"),
    (11, fig11, "Fig. 11: Opening radius of the primary mirror with the two drives (A1 deploying, center fixed)"),
    (12, fig12, "Fig. 12: Angular velocity of the deploying sub-mirror A1 with the two drives"),
    (13, fig13, "Fig. 13: Angular acceleration of A1 with the two drives"),
    (14, fig14, "Fig. 14: z-deformation of Q0 with the two drives"),
    (15, fig15, "Fig. 15: z-deformation of JQ0 (the hinge joint on the center mirror's edge, against the hub) with the two drives"),
    (16, fig16, "Fig. 16: Deployment motion with one, two and four sub-mirrors deploying together (free-floating, servo)"),
    (17, fig17, "Fig. 17: Force on the center of the primary mirror (from the mirror on the hub and shaft) and so on the satellite body, which is one rigid body with them, for the three strategies"),
    (18, fig18, "Fig. 18: Displacement of the primary mirror center and of the satellite body center, A1 deploying alone"),
    (19, fig19, "Fig. 19: Displacement of the primary mirror center and of the satellite body center, A1 and A5 deploying together"),
    (20, fig20, "Fig. 20: Displacement of the primary mirror center and of the satellite body center, A1, A3, A5 and A7 deploying together"),
    (21, fig21, "Fig. 21: Pointing angular deviation of the primary mirror (its optical axis against the initial one) with the three strategies (the symmetric ones: zero to round-off)"),
    (22, fig22, "Fig. 22: z-displacement at the center of the primary mirror and of the satellite body with the three strategies"),
    (23, fig23, "Fig. 23: z-displacement of the hinge joints with the three strategies"),
)
