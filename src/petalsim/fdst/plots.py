"""Plots of F-DST results: one variable on a matplotlib axis, or every quantity group as PNGs.

Workflow::

    import petalsim as ps
    ds = ps.open_results("out/results.nc")          # or the Dataset petalsim.run returned
    ax = ps.plot(ds, "q0_deformation")               # display units, onto a new or given axis
    paths = ps.plots.write_plots(ds, "out/plots")    # what petalsim run writes

Display units: deg, deg/s, mm, um, arcsec or deg. Per-petal variables show only the petals that
move (their opening angle changes), axes carry no offset, and the aperture's surface RMS has its
own panel beside the sub-mirrors'. A plot whose variables are absent, or hold no finite value, is
skipped. matplotlib is imported only here; PNGs are drawn off-screen (no pyplot, no display).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import units
from ..errors import InputError

__all__ = ["write_plots", "plot", "PLOTS", "plot_zernike", "plot_surface_maps", "plot_frequencies"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PlotSpec:
    """One PNG: ``file``, ``title``, the variables drawn in it, and its display unit."""
    file: str
    title: str
    variables: tuple[str, ...]
    unit: str                   # display unit, or "auto-angle" (arcsec or deg, by magnitude)
    ylabel: str
    relative: bool = False      # plot the change since the first frame
    log: bool = False           # logarithmic y axis (of the absolute value)
    panels: tuple = ()          # variables drawn on a panel of their own, right of the others


PLOTS = (
    PlotSpec("opening_angle.png", "Hinge opening angle", ("opening_angle",), "deg", "opening angle"),
    PlotSpec("opening_rate.png", "Hinge opening rate", ("opening_rate",), "deg/s", "opening rate"),
    PlotSpec("opening_accel.png", "Hinge opening acceleration", ("opening_accel",), "deg/s^2",
             "opening acceleration"),
    PlotSpec("hinge_torque.png", "Hinge drive torque (positive opening)", ("hinge_torque",), "N m", "torque"),
    PlotSpec("opening_radius.png", "Opening radius of the primary mirror",
             ("opening_radius", "petal_opening_radius"), "mm", "radius"),
    PlotSpec("q0_deformation.png", "Elastic z-deformation of Q0 (petal rim midpoint)",
             ("q0_deformation",), "mm", "deformation"),
    PlotSpec("jq0_deformation.png", "Elastic z-deformation of JQ0 (hinge joint on the center mirror)",
             ("jq0_deformation",), "mm", "deformation"),
    PlotSpec("hinge_z_displacement.png", "z-displacement of the hinge joints",
             ("hinge_z_displacement",), "mm", "displacement"),
    PlotSpec("pointing_deviation.png", "Pointing deviation of the optical axis",
             ("pointing_deviation", "pointing_deviation_x", "pointing_deviation_y"), "auto-angle", "angle"),
    PlotSpec("mirror_center_displacement.png", "Displacement of the mirror center",
             ("mirror_center_displacement",), "mm", "displacement"),
    PlotSpec("satellite_displacement.png", "Displacement of the satellite body",
             ("satellite_displacement",), "mm", "displacement"),
    PlotSpec("center_force.png", "Force from the mirror on the shaft", ("center_force",), "N", "force"),
    PlotSpec("surface_rms.png", "Surface RMS error",
             ("surface_rms",), "um", "RMS (own rigid motion removed)",
             panels=("surface_rms_total", "surface_rms_total_ptt")),
    PlotSpec("strehl.png", "Strehl ratio of the deployed aperture", ("strehl", "strehl_psf"), "1",
             "Strehl ratio", panels=("wavefront_rms",)),
    PlotSpec("segment_piston.png", "Petal piston relative to the best-fit whole mirror",
             ("segment_piston",), "nm", "piston (surface)"),
    PlotSpec("segment_tilt.png", "Petal tip (x slope) and tilt (y slope) relative to the best-fit whole mirror",
             ("segment_tip", "segment_tilt"), "arcsec", "slope"),
    PlotSpec("energy.png", "Total mechanical energy", ("energy",), "J", "energy"),
    PlotSpec("momentum_linear.png", "Linear momentum, change since start", ("momentum_linear",),
             "kg m/s", "momentum change", relative=True),
    PlotSpec("momentum_angular.png", "Angular momentum, change since start", ("momentum_angular",),
             "kg m^2/s", "momentum change", relative=True),
    PlotSpec("center_of_mass.png", "System centre of mass, change since start", ("center_of_mass",),
             "mm", "displacement", relative=True),
    PlotSpec("constraint_violation.png", "Constraint violation", ("constraint_violation",), "m",
             "max |Phi|", log=True),
)


def _factor(unit: str) -> float:
    """Multiply an SI value by this to get ``unit``."""
    return 1.0 / units.parse_unit(unit)[0]


def _series(ds, name):
    """(label, values (n_time,)) for each column of variable ``name``."""
    da = ds[name]
    if da.ndim == 1:
        return [(name, np.asarray(da.values, dtype=float))]
    other = [d for d in da.dims if d != "time"]
    flat = da.stack(_col=other) if len(other) > 1 else da
    col = "_col" if len(other) > 1 else other[0]
    flat = flat.transpose("time", col)
    labels = [str(v) if not isinstance(v, tuple) else "/".join(map(str, v)) for v in flat[col].values] \
        if col in flat.coords else [str(i) for i in range(flat.shape[1])]
    return [(f"{name}[{lab}]", np.asarray(flat.values[:, j], dtype=float)) for j, lab in enumerate(labels)]


def _moving_petals(ds) -> set | None:
    """Petals whose opening angle changes during the run (None: no such information)."""
    if "opening_angle" not in ds.data_vars:
        return None
    a = np.asarray(ds["opening_angle"].values, dtype=float)
    moved = np.nanmax(a, axis=0) - np.nanmin(a, axis=0) > 1e-9
    return {str(p) for p, m in zip(ds["petal"].values, moved) if m}


def _draw(ax, ds, variables, spec: PlotSpec, unit: str | None = None) -> bool:
    """Draw ``variables`` of ``ds`` on ``ax`` in display units; False if nothing to draw."""
    present = [v for v in variables if v in ds.data_vars]
    moving = _moving_petals(ds)
    series = []
    for v in present:
        for lab, y in _series(ds, v):
            petal = lab.split("[")[-1].rstrip("]") if "[" in lab else None
            if moving and "petal" in ds[v].dims and petal not in moving:
                continue                    # folded (held) petals: flat lines that hide the rest
            if np.isfinite(y).any():
                series.append((lab, y))
    if not series:
        return False
    t = np.asarray(ds["time"].values, dtype=float)
    unit = unit or spec.unit
    if unit == "auto-angle":
        peak = max(np.nanmax(np.abs(y)) for _, y in series)
        unit = "arcsec" if peak * _factor("deg") < 0.1 else "deg"
    f = _factor(unit)
    for lab, y in series:
        if spec.relative:
            first = y[np.isfinite(y)][0]
            y = y - first
        y = y * f
        if spec.log:
            y = np.where(np.abs(y) > 0, np.abs(y), np.nan)
        short = lab.split("[")[-1].rstrip("]") if len(present) == 1 and "[" in lab else lab
        ax.plot(t, y, label=short, lw=1.2)
    if spec.log and any(np.isfinite(y).any() for _, y in series):
        ax.set_yscale("log")
    else:
        ax.ticklabel_format(axis="y", useOffset=False)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"{spec.ylabel} [{unit}]")
    ax.grid(True, alpha=0.3)
    if len(series) > 1:
        ax.legend(fontsize=8, ncols=min(4, math.ceil(len(series) / 3)))
    return True


def _plot(ds, spec: PlotSpec, path: Path, title_suffix: str) -> bool:
    from matplotlib.figure import Figure
    panel = [v for v in spec.panels if v in ds.data_vars and np.isfinite(ds[v].values).any()]
    fig = Figure(figsize=(11.0 if panel else 7.5, 4.2), layout="constrained")
    axes = fig.subplots(1, 2, width_ratios=(3, 2)) if panel else [fig.add_subplot()]
    if not _draw(axes[0], ds, spec.variables, spec):
        return False
    if panel:
        side = (PlotSpec(spec.file, "", tuple(panel), "nm", "RMS wavefront error")
                if panel == ["wavefront_rms"] else
                PlotSpec(spec.file, "", tuple(panel), spec.unit, "RMS of the deployed aperture"))
        _draw(axes[1], ds, panel, side)
    fig.suptitle(spec.title + title_suffix, fontsize=10)
    fig.savefig(path, dpi=110)
    return True


def plot(ds, variable: str, ax=None, unit: str | None = None):
    """Draw one variable of a results Dataset over time on ``ax`` (a new figure if None), in
    its display unit (or ``unit``); per-petal variables show the moving petals. Returns the axis.
    """
    if variable not in ds.data_vars:
        raise InputError(f"variable: {variable!r} is not in the results; they hold "
                         f"{', '.join(sorted(ds.data_vars))}")
    spec = next((s for s in PLOTS if variable in s.variables or variable in s.panels), None)
    spec = spec or PlotSpec("", variable, (variable,), ds[variable].attrs.get("units", "1"), variable)
    if ax is None:
        from matplotlib.figure import Figure
        ax = Figure(figsize=(7.5, 4.2), layout="constrained").add_subplot()
    _draw(ax, ds, (variable,), spec, unit)
    ax.set_title(spec.title if spec.file else ds[variable].attrs.get("long_name", variable), fontsize=9)
    return ax


def write_plots(results, out_dir, specs=PLOTS) -> list[Path]:
    """Write one PNG per spec whose variables exist in ``results`` (a path or a Dataset).

    Returns the paths written. A plot that fails is logged and skipped, so that what can be
    drawn from a partial file still is.
    """
    import xarray as xr
    ds = results if isinstance(results, xr.Dataset) else xr.load_dataset(results, engine="h5netcdf")
    out = Path(out_dir)
    if ds.sizes.get("time", 0) == 0:
        return []
    name = ds.attrs.get("scenario_name", "")
    suffix = f" — {name}" if name else ""
    written = []
    drawers = [(spec.file, lambda path, spec=spec: _plot(ds, spec, path, suffix)) for spec in specs]
    if specs is PLOTS:
        drawers += [("zernike.png", lambda path: plot_zernike(ds, path, suffix)),
                    ("surface_error_map.png", lambda path: plot_surface_maps(ds, path, suffix)),
                    ("frequencies.png", lambda path: plot_frequencies(ds, path, suffix))]
    for file, draw in drawers:
        path = out / file
        try:
            if draw(path):
                written.append(path)
        except Exception as exc:        # one broken variable must not lose the other plots
            log.warning("plot %s skipped: %s: %s", file, type(exc).__name__, exc)
    return written


def _length_unit(peak: float) -> str:
    return "nm" if peak < 1e-6 else ("um" if peak < 1e-3 else "mm")


def plot_zernike(ds, path, suffix: str = "", n_leading: int = 8) -> bool:
    """The ``n_leading`` Zernike coefficients with the largest magnitude over the run, over time."""
    if "zernike" not in ds.data_vars or not np.isfinite(ds["zernike"].values).any():
        return False
    from matplotlib.figure import Figure
    z = np.asarray(ds["zernike"].values, float)
    peak = np.nanmax(np.abs(z), axis=0)
    lead = np.argsort(np.nan_to_num(peak, nan=-1.0))[::-1][:n_leading]
    unit = _length_unit(float(np.nanmax(peak)))
    f = _factor(unit)
    names = ds["zernike_name"].values if "zernike_name" in ds else [str(j + 1) for j in range(z.shape[1])]
    t = np.asarray(ds["time"].values, float)
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for j in sorted(lead):
        ax.plot(t, z[:, j] * f, lw=1.2, label=f"Z{j + 1} {names[j]}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"coefficient (surface RMS) [{unit}]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncols=2)
    fig.suptitle("Leading Zernike terms of the surface error (Noll)" + suffix, fontsize=10)
    fig.savefig(path, dpi=110)
    return True


def plot_surface_maps(ds, path, suffix: str = "") -> bool:
    """The surface error maps at their times, side by side on one colour scale."""
    if "surface_error_map" not in ds.data_vars:
        return False
    from matplotlib.figure import Figure
    maps = np.asarray(ds["surface_error_map"].values, float)
    if not np.isfinite(maps).any():
        return False
    peak = float(np.nanmax(np.abs(maps)))
    unit = _length_unit(peak)
    f = _factor(unit)
    x = np.asarray(ds["pupil_x"].values, float) * 1e3
    ext = (x[0], x[-1], x[0], x[-1])
    n = len(maps)
    fig = Figure(figsize=(3.6 * n + 1.2, 3.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, n))
    for ax, m, t in zip(axes, maps, ds["map_time"].values):
        im = ax.imshow(m * f, origin="lower", extent=ext, cmap="RdBu_r", vmin=-peak * f, vmax=peak * f)
        ax.set_title(f"t = {float(t):.3g} s", fontsize=9)
        ax.set_xlabel("x [mm]")
        ax.set_aspect("equal")
    axes[0].set_ylabel("y [mm]")
    fig.colorbar(im, ax=list(axes), label=f"surface error normal to the paraboloid [{unit}]")
    fig.suptitle("Surface error of the deployed aperture" + suffix, fontsize=10)
    fig.savefig(path, dpi=110)
    return True


def plot_frequencies(ds, path, suffix: str = "") -> bool:
    """Natural frequencies against the mean opening angle of the moving petals (against time
    when no petal moves)."""
    if "frequency" not in ds.data_vars or ds.sizes.get("time_modes", 0) == 0:
        return False
    from matplotlib.figure import Figure
    fr = np.asarray(ds["frequency"].values, float)
    ang = np.asarray(ds["modes_opening_angle"].values, float)
    moving = np.ptp(ang, axis=0) > 1e-9 if len(ang) > 1 else np.zeros(ang.shape[1], bool)
    if moving.any():
        x, xlabel = np.degrees(ang[:, moving].mean(axis=1)), "opening angle of the moving petals [deg]"
    else:
        x, xlabel = np.asarray(ds["time_modes"].values, float), "time [s]"
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.add_subplot()
    elastic = fr > 1e-2            # the rigid-body modes of a free-floating system sit at zero
    for k in range(fr.shape[1]):
        ax.plot(x, np.where(elastic[:, k], fr[:, k], np.nan), "o-", ms=3, lw=0.8, label=f"mode {k + 1}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("frequency [Hz]")
    ax.grid(True, alpha=0.3)
    if fr.shape[1] <= 12:
        ax.legend(fontsize=7, ncols=3)
    fig.suptitle("Natural frequencies along the deployment" + suffix, fontsize=10)
    fig.savefig(path, dpi=110)
    return True
