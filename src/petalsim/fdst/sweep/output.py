"""The sweep's results: ``sweep.nc`` (axes as dimensions, one variable per metric), plots over
the axes and the table of the best points."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..names import PETALS as _PETALS
from ..summary import METRICS
from .spec import SweepSpec



def _dataset(spec: SweepSpec, results: dict):
    import xarray as xr
    shape, dims = spec.shape, spec.dims
    coords = {}
    for k, (vals, unit) in spec.coords.items():
        coords[k] = xr.Variable((k,), np.asarray(vals), attrs={"units": unit or "1"})
    if spec.n_samples:
        coords["sample"] = np.arange(spec.n_samples)
        for k, (vals, unit) in spec.random_fields.items():
            coords[k] = xr.Variable(("sample",), np.asarray(vals), attrs={"units": unit or "1"})
    data = {}
    for m in spec.metrics:
        unit, per_petal, doc = METRICS[m]
        arr = np.full(shape + ((len(_PETALS),) if per_petal else ()), np.nan)
        for k, p in enumerate(spec.points):
            v = results[k].get("metrics", {}).get(m)
            if v is not None:
                arr[p.index] = np.asarray(v, float)
        data[m] = xr.Variable(dims + (("petal",) if per_petal else ()), arr,
                              attrs={"units": unit, "long_name": doc})
    status = np.empty(shape, dtype=object)
    error = np.empty(shape, dtype=object)
    pid = np.empty(shape, dtype=object)
    for k, p in enumerate(spec.points):
        status[p.index] = results[k]["status"]
        error[p.index] = results[k].get("error", "")
        pid[p.index] = p.point_id
    data["status"] = xr.Variable(dims, status.astype(str), attrs={"long_name": "completed or failed"})
    data["error"] = xr.Variable(dims, error.astype(str), attrs={"long_name": "why the point failed (empty if completed)"})
    data["point_id"] = xr.Variable(dims, pid.astype(str),
                                   attrs={"long_name": "sha256 of the point scenario's TOML: its folder runs/<point_id>"})
    if any(METRICS[m][1] for m in spec.metrics):
        coords["petal"] = list(_PETALS)
    ds = xr.Dataset(data, coords=coords)
    n_ok = int(sum(r["status"] == "completed" for r in results.values()))
    ds.attrs.update(title=f"petalsim sweep: {spec.name}", description=spec.description,
                    base_scenario=spec.base.to_toml(), rank=spec.rank,
                    n_points=len(spec.points), n_completed=n_ok, n_failed=len(spec.points) - n_ok,
                    units_convention="metrics in SI (m, rad, s, N m); axes in the scenario's display units")
    return ds


def _reduce_petal(da):
    """A per-petal metric over the axes: the largest over the petals (the slowest hinge)."""
    if "petal" not in da.dims:
        return da
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return da.max("petal", skipna=True)


_DISPLAY = {"m": ("mm", 1e3), "rad": ("arcsec", 180.0 / math.pi * 3600.0), "s": ("s", 1.0),
            "N m": ("N m", 1.0)}


def best_points(ds, n: int = 5) -> list[str]:
    """The ``n`` completed points with the lowest value of the sweep's ``rank`` metric, as lines
    of a table: axis values, then the rank metric and the first three others in display units
    (mm, arcsec, s, N m; a per-petal metric as its largest over the petals)."""
    rank = ds.attrs.get("rank")
    if rank not in ds.data_vars:
        return []
    metrics = [rank] + [m for m in ds.data_vars if m in METRICS and m != rank][:3]
    r = _reduce_petal(ds[rank]).values.ravel()
    ok = (ds["status"].values.ravel() == "completed") & np.isfinite(r)
    order = [i for i in np.argsort(np.where(ok, r, np.inf), kind="stable") if ok[i]][:n]
    dims = [d for d in ds["status"].dims]
    head = [f"{d} [{ds[d].attrs.get('units', '')}]" if d in ds.coords else d for d in dims]
    shown = {m: _DISPLAY.get(ds[m].attrs["units"], (ds[m].attrs["units"], 1.0)) for m in metrics}
    head += [f"{m} [{shown[m][0]}]" for m in metrics]
    rows = []
    shape = ds["status"].shape
    for flat in order:
        idx = np.unravel_index(flat, shape)
        cells = [str(ds[d].values[i]) for d, i in zip(dims, idx)]
        for m in metrics:
            v = float(_reduce_petal(ds[m]).values[idx]) * shown[m][1]
            cells.append(f"{v:.4g}")
        rows.append(cells)
    if not rows:
        return [f"best points by {rank}: none completed"]
    w = [max(len(h), *(len(r[j]) for r in rows)) for j, h in enumerate(head)]
    lines = [f"best points by {rank} (lowest first):",
             "  ".join(h.rjust(w[j]) for j, h in enumerate(head))]
    lines += ["  ".join(c.rjust(w[j]) for j, c in enumerate(r)) for r in rows]
    return lines


def write_plots(ds, folder) -> list[Path]:
    """``folder/<metric>.png`` for every metric: a line over one axis (a line per value of the
    second dimension if it is ``sample``-free and small), a heat map over two; none for more.
    Per-petal metrics show the largest over the petals."""
    from matplotlib.figure import Figure
    dims = [d for d in ds["status"].dims]
    if not dims or len(dims) > 2:
        return []
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for m in [m for m in ds.data_vars if m in METRICS]:
        da = _reduce_petal(ds[m])
        unit, f = _DISPLAY.get(da.attrs.get("units", ds[m].attrs["units"]), (ds[m].attrs["units"], 1.0))
        vals = np.asarray(da.values, float) * f
        fig = Figure(figsize=(6.5, 4.2), layout="constrained")
        ax = fig.add_subplot()

        def label(d):
            u = ds[d].attrs.get("units", "") if d in ds.coords else ""
            return f"{d} [{u}]" if u and u != "1" else d

        def axis_vals(d):
            v = ds[d].values
            return v if np.issubdtype(v.dtype, np.number) else np.arange(len(v))

        if len(dims) == 1:
            ax.plot(axis_vals(dims[0]), vals, "o-")
            ax.set_xlabel(label(dims[0]))
            ax.set_ylabel(f"{m} [{unit}]")
        else:
            x, y = ds[dims[1]].values, ds[dims[0]].values
            im = ax.imshow(vals, origin="lower", aspect="auto", cmap="viridis")
            ax.set_xticks(range(len(x)), [f"{v:g}" if isinstance(v, (float, np.floating)) else str(v) for v in x])
            ax.set_yticks(range(len(y)), [f"{v:g}" if isinstance(v, (float, np.floating)) else str(v) for v in y])
            ax.set_xlabel(label(dims[1]))
            ax.set_ylabel(label(dims[0]))
            fig.colorbar(im, ax=ax, label=f"{m} [{unit}]")
            for i in range(vals.shape[0]):
                for j in range(vals.shape[1]):
                    if np.isfinite(vals[i, j]):
                        ax.text(j, i, f"{vals[i, j]:.3g}", ha="center", va="center", color="w", fontsize=8)
        suffix = " (slowest hinge)" if "petal" in ds[m].dims else ""
        ax.set_title(f"{m}{suffix}")
        p = folder / f"{m}.png"
        fig.savefig(p, dpi=110)
        paths.append(p)
    return paths
