"""The figures of a run, computed from its Dataset: one definition each, used by the run summary
(the ``summary_*`` attributes of results.nc and the CLI's closing lines), the report and the
sweeps' metrics (SI units throughout).

Definitions:

* *peak* of a variable: the largest absolute value over the outputs of the run (and over the
  petals or sub-mirrors where the variable has them; NaN where it has no finite value), with the
  label (petal, sub-mirror) and the time where it is reached;
* *deploy time* of a petal: the first output time at which ``petal_deployed`` is set, for a petal
  whose opening angle is not zero at some output (a held petal has no deploy time); NaN when it
  does not deploy;
* *settling time* of a hinge: the first output time after which, to the end, ``|opening_rate|``
  <= :data:`RATE_BAND` of its peak and the opening angle is within :data:`ANGLE_BAND` of its
  travel (``max - min``) from its final value; NaN for a hinge that travels no more than
  :data:`MIN_TRAVEL` or is outside the bands at the last output.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from .names import PETALS

#: settling bands: of the peak opening rate, and of the hinge's travel
RATE_BAND, ANGLE_BAND = 0.02, 0.01
#: a hinge whose opening angle travels less than this [rad] does not move (a held hinge drifts by
#: roundoff only)
MIN_TRAVEL = 1e-6

#: the sweeps' metrics: name -> (SI unit, per petal, description)
METRICS: dict[str, tuple[str, bool, str]] = {
    "pointing_deviation_peak": ("rad", False, "peak angle of the optical axis from its initial direction"),
    "q0_deformation_peak": ("m", False, "peak |elastic deformation of Q0| (petal rim midpoint), any petal"),
    "jq0_deformation_peak": ("m", False, "peak |elastic deformation of JQ0| (center mirror edge midpoint), any petal"),
    "surface_rms_peak": ("m", False, "peak surface RMS of any sub-mirror"),
    "surface_rms_final": ("m", False, "largest sub-mirror surface RMS at the last output"),
    "surface_rms_total_final": ("m", False, "aperture surface RMS at the last output (NaN while not deployed)"),
    "settling_time": ("s", True, "first time after which |opening_rate| <= 2% of its peak and the opening "
                                 "angle stays within 1% of its travel from its final value (NaN: not moving "
                                 "or not settled)"),
    "hinge_torque_peak": ("N m", False, "peak |drive torque| of any hinge"),
    "satellite_displacement_peak": ("m", False, "peak magnitude of the satellite body's displacement"),
    "deploy_time": ("s", True, "first time a petal that moves is at its deployed angle (NaN: not deployed)"),
}

DEFAULT_METRICS = ("pointing_deviation_peak", "q0_deformation_peak", "jq0_deformation_peak",
                   "surface_rms_peak", "surface_rms_final", "settling_time", "hinge_torque_peak",
                   "satellite_displacement_peak")


# ---- the definitions -------------------------------------------------------------------------
def _abs_over_time(ds, name, norm_axis=None, **sel):
    """``|values|`` of ``name`` (selected; the norm over ``norm_axis`` first) as ``(time, rest)``,
    or None where the run has no output or no such variable."""
    if name not in ds.data_vars or ds.sizes.get("time", 0) == 0:
        return None
    da = ds[name].sel(**sel) if sel else ds[name]
    a = np.asarray(da.values, float)
    if norm_axis is not None:
        a = np.linalg.norm(a, axis=norm_axis)
    return da, np.abs(a)


def peak(ds, name, norm_axis=None) -> tuple[float, str]:
    """The peak of ``name`` (see the module docstring) and the label of its second dimension
    there ("" for a variable over time only or with ``norm_axis``); (NaN, "") without values."""
    found = _abs_over_time(ds, name, norm_axis)
    if found is None or not np.isfinite(found[1]).any():
        return math.nan, ""
    da, a = found
    idx = np.unravel_index(np.nanargmax(a), a.shape)
    label = str(da[da.dims[1]].values[idx[1]]) if a.ndim > 1 else ""
    return float(a[idx]), label


def peak_time(ds, name, **sel) -> tuple[float, float]:
    """The peak of ``name`` selected by ``sel`` (e.g. ``petal="A1"``) and its time [s]; (NaN, NaN)
    without values."""
    found = _abs_over_time(ds, name, **sel)
    if found is None:
        return math.nan, math.nan
    a = found[1]
    if a.ndim > 1:
        a = a.max(axis=tuple(range(1, a.ndim)))
    if not np.isfinite(a).any():
        return math.nan, math.nan
    i = int(np.nanargmax(a))
    return float(a[i]), float(ds["time"].values[i])


def deploy_times(ds) -> np.ndarray:
    """The deploy time [s] of each petal (see the module docstring), ``(n_petal,)``."""
    n = ds.sizes.get("time", 0)
    if n == 0 or "petal_deployed" not in ds.data_vars or "opening_angle" not in ds.data_vars:
        return np.full(len(PETALS), np.nan)
    deployed = np.asarray(ds["petal_deployed"].values) > 0.5
    t = np.asarray(ds["time"].values)
    moved = np.abs(np.asarray(ds["opening_angle"].values)).max(axis=0) > 0.0
    return np.array([t[np.argmax(deployed[:, k])] if deployed[:, k].any() and moved[k] else np.nan
                     for k in range(deployed.shape[1])])


def settling_times(t, angle, rate) -> np.ndarray:
    """Settling time [s] of each hinge (see the module docstring): ``t (n,)``, ``angle`` and
    ``rate`` ``(n, n_petal)`` [rad, rad/s]."""
    t, angle, rate = np.asarray(t, float), np.asarray(angle, float), np.asarray(rate, float)
    out = np.full(angle.shape[1], np.nan)
    for k in range(angle.shape[1]):
        a, r = angle[:, k], np.abs(rate[:, k])
        travel = np.nanmax(a) - np.nanmin(a)
        top = np.nanmax(r)
        if not (travel > MIN_TRAVEL and top > 0):
            continue
        bad = (r > RATE_BAND * top) | (np.abs(a - a[-1]) > ANGLE_BAND * travel) | ~np.isfinite(a)
        if bad[-1]:
            continue
        idx = np.flatnonzero(bad)
        out[k] = t[idx[-1] + 1] if idx.size else t[0]
    return out


def _final_largest(ds, name) -> float:
    """The largest value of ``name`` at the last output (NaN without one)."""
    if name not in ds.data_vars or ds.sizes.get("time", 0) == 0:
        return math.nan
    last = np.atleast_1d(np.asarray(ds[name].values[-1], float))
    return float(np.nanmax(last)) if np.isfinite(last).any() else math.nan


def _lowest_elastic_frequency(ds) -> float:
    """The lowest elastic frequency [Hz] of the last modal analysis (free-floating: the six lowest,
    the rigid-body modes, left out)."""
    f = np.asarray(ds["frequency"].values, float)[-1]
    f = f[np.isfinite(f)]
    n_rigid = int(ds.attrs.get("rigid_body_modes", 0))
    elastic = np.sort(f[np.argsort(np.abs(f))[n_rigid:]])
    return float(elastic.min()) if elastic.size else np.nan


# ---- the run summary -------------------------------------------------------------------------
def summarize(ds) -> dict:
    """The key figures of a run (SI): peak pointing deviation [rad], peak |Q0| and |JQ0|
    deformation [m] (with the petal), peak sub-mirror surface RMS [m] (with the sub-mirror), the
    deploy time of each petal [s]; once the aperture is deployed, the peak and final wavefront
    RMS [m], the final Strehl ratio and the peak co-phasing errors; with modes, the lowest
    elastic frequency [Hz] of the last analysis."""
    out = {}
    if ds.sizes.get("time", 0) == 0:
        return out
    out["pointing_deviation"], _ = peak(ds, "pointing_deviation")
    out["q0_deformation"], out["q0_petal"] = peak(ds, "q0_deformation")
    out["jq0_deformation"], out["jq0_petal"] = peak(ds, "jq0_deformation")
    out["surface_rms"], out["surface_rms_submirror"] = peak(ds, "surface_rms")
    if "wavefront_rms" in ds.data_vars and np.isfinite(ds["wavefront_rms"].values).any():
        w = np.asarray(ds["wavefront_rms"].values, float)
        ok = np.isfinite(w)
        out["wavefront_rms_peak"] = float(w[ok].max())
        out["wavefront_rms_final"] = float(w[ok][-1])
        out["strehl_final"] = float(np.asarray(ds["strehl"].values, float)[ok][-1])
        for name in ("segment_piston", "segment_tip", "segment_tilt"):
            if name in ds.data_vars:
                out[f"{name}_peak"] = float(np.nanmax(np.abs(np.asarray(ds[name].values, float)[ok])))
    if "frequency" in ds.data_vars and ds.sizes.get("time_modes", 0):
        out["modes_time"] = float(ds["time_modes"].values[-1])
        out["frequency_lowest"] = _lowest_elastic_frequency(ds)
    if "petal_deployed" in ds.data_vars and "opening_angle" in ds.data_vars:
        out["deploy_times"] = deploy_times(ds)
    return out


def format_summary(ds) -> list[str]:
    """The run summary of results.nc's attributes as a few lines (display units: arcsec, mm or
    um, s)."""
    a = ds.attrs
    lines = [f"status {a.get('status')}: {a.get('stop_reason')} ({a.get('n_steps', -1)} steps, "
             f"{a.get('wall_time', float('nan')):.1f} s wall)"]
    if "summary_pointing_deviation" not in a:
        return lines

    def length(x):
        return f"{x * 1e3:.4g} mm" if abs(x) >= 1e-4 else f"{x * 1e6:.4g} um"

    lines.append(f"peak pointing deviation {np.degrees(a['summary_pointing_deviation']) * 3600:.4g} arcsec")
    lines.append(f"peak Q0 deformation {length(a['summary_q0_deformation'])} ({a['summary_q0_petal']}), "
                 f"peak JQ0 deformation {length(a['summary_jq0_deformation'])} ({a['summary_jq0_petal']})")
    lines.append(f"peak surface RMS {length(a['summary_surface_rms'])} ({a['summary_surface_rms_submirror']})")
    if "summary_wavefront_rms_peak" in a:
        def wave(x):
            return f"{x * 1e9:.4g} nm" if abs(x) < 1e-6 else length(x)

        lines.append(f"deployed aperture: wavefront RMS (piston/tip/tilt removed) peak "
                     f"{wave(a['summary_wavefront_rms_peak'])}, final "
                     f"{wave(a['summary_wavefront_rms_final'])}; Strehl at the end "
                     f"{a['summary_strehl_final']:.3g}")
        if "summary_segment_piston_peak" in a:
            arcsec = np.degrees(1.0) * 3600.0
            lines.append(f"petal co-phasing errors (peak): piston {wave(a['summary_segment_piston_peak'])}, "
                         f"tip {a['summary_segment_tip_peak'] * arcsec:.4g} arcsec, "
                         f"tilt {a['summary_segment_tilt_peak'] * arcsec:.4g} arcsec")
    if "summary_frequency_lowest" in a:
        lines.append(f"lowest elastic frequency {a['summary_frequency_lowest']:.4g} Hz "
                     f"(modes at t = {a['summary_modes_time']:.3g} s)")
    times = np.atleast_1d(a.get("summary_deploy_times", np.zeros(0)))
    dep = [f"{p} {t:.3g} s" for p, t in zip(PETALS, times) if np.isfinite(t)]
    lines.append("deployed: " + (", ".join(dep) if dep else "none"))
    return lines


# ---- the sweeps' metrics ---------------------------------------------------------------------
def _settling(ds) -> list:
    if ds.sizes.get("time", 0) == 0:
        return [math.nan] * len(PETALS)
    return settling_times(ds["time"].values, ds["opening_angle"].values, ds["opening_rate"].values).tolist()


_METRIC_OF = {
    "pointing_deviation_peak": lambda ds: peak(ds, "pointing_deviation")[0],
    "q0_deformation_peak": lambda ds: peak(ds, "q0_deformation")[0],
    "jq0_deformation_peak": lambda ds: peak(ds, "jq0_deformation")[0],
    "surface_rms_peak": lambda ds: peak(ds, "surface_rms")[0],
    "surface_rms_final": lambda ds: _final_largest(ds, "surface_rms"),
    "surface_rms_total_final": lambda ds: _final_largest(ds, "surface_rms_total"),
    "hinge_torque_peak": lambda ds: peak(ds, "hinge_torque")[0],
    "satellite_displacement_peak": lambda ds: peak(ds, "satellite_displacement", norm_axis=1)[0],
    "settling_time": _settling,
    "deploy_time": lambda ds: deploy_times(ds).tolist(),
}


def compute_metrics(ds, names=DEFAULT_METRICS) -> dict:
    """The metrics ``names`` (see :data:`METRICS`) of one run's Dataset, SI: a float each, or a
    list of one float per petal (A1..A8) for the per-petal ones."""
    for name in names:
        if name not in METRICS:
            raise InputError(f"metrics: unknown metric {name!r}; the metrics are {', '.join(METRICS)}")
    return {name: _METRIC_OF[name](ds) for name in names}
