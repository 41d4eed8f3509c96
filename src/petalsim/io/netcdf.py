"""Incremental ``results.nc``: time series written as the run goes, readable after a kill.

Workflow::

    w = ResultsWriter("out/results.nc", VARIABLES, attrs={"scenario": sc.to_toml()})
    for frame in ...:
        w.append(frame.time, frame.values)       # name -> array of shape (sizes of dims)
    w.close("completed", "reached t_end = 10 s")
    ds = open_results("out/results.nc")          # xarray.Dataset, loaded into memory

Crash safety: the frames are kept in memory and the whole file is rewritten to
``results.nc.tmp`` and moved onto ``results.nc`` with :func:`os.replace` (atomic on POSIX) at
most every ``flush_interval`` seconds of wall time (and at least every ``flush_frames`` frames
when given). So ``results.nc`` is always a complete file: the last flushed state, whose
``status`` attribute is ``"running"`` until :meth:`ResultsWriter.close` records the final
``status`` and ``stop_reason``. A run killed with SIGKILL leaves the frames up to the last
flush. Rewriting costs time proportional to the file, so the interval grows to keep the
writing below ~5 % of the wall time.

Layout: dimension ``time`` [s] first, then each variable's own dimensions; ``petal`` is
``A1..A8``, ``xyz`` is ``x, y, z``, ``submirror`` is ``C, A1..A8``. Every variable carries
``units`` (SI, UDUNITS spelling) and ``long_name`` attributes.
"""
from __future__ import annotations

import math
import os
import time as _time
from pathlib import Path

import numpy as np

__all__ = ["ResultsWriter", "open_results", "DEFAULT_COORDS"]

#: coordinate values of the dimensions petalsim uses
DEFAULT_COORDS = {"xyz": ("x", "y", "z")}
RUNNING = "running"


def open_results(path):
    """Open a ``results.nc`` as an :class:`xarray.Dataset` fully loaded into memory."""
    import xarray as xr
    return xr.load_dataset(path, engine="h5netcdf")


def _attr(v):
    if isinstance(v, bool):
        return int(v)
    if v is None:
        return ""
    if isinstance(v, (str, int, float, np.integer, np.floating)):
        return v
    if isinstance(v, (list, tuple, np.ndarray)):
        return np.asarray(v)
    return str(v)


class ResultsWriter:
    """Write a time series of named variables to a NetCDF4 file, readable at any moment.

    Parameters
    ----------
    path
        The ``results.nc`` to write (its directory must exist); an older file is replaced.
        ``None`` keeps the frames in memory only (:meth:`dataset`).
    variables
        name -> ``(dims after time, units, long_name)``, e.g.
        ``{"hinge_angle": (("petal",), "rad", "fold angle still to go")}``.
    attrs
        Global attributes (str, numbers; bools are stored as 0/1), e.g. the scenario as TOML.
    coords
        Extra or overriding coordinate values per dimension (default :data:`DEFAULT_COORDS`);
        a dimension without coordinates takes its size from the first value given.
    flush_interval
        Least wall time between two rewrites of the file [s]; 0 rewrites at every frame.
    flush_frames
        Also rewrite after this many new frames (None: time-based only).
    """

    def __init__(self, path, variables: dict, attrs: dict | None = None, *, coords: dict | None = None,
                 flush_interval: float = 2.0, flush_frames: int | None = None):
        self.path = None if path is None else Path(path)
        self.tmp_path = None if path is None else self.path.with_name(self.path.name + ".tmp")
        self.variables = {k: (tuple(d), str(u), str(ln)) for k, (d, u, ln) in variables.items()}
        self.attrs = {k: _attr(v) for k, v in (attrs or {}).items()}
        self.coords = {**DEFAULT_COORDS, **{k: tuple(v) for k, v in (coords or {}).items()}}
        self.flush_interval = float(flush_interval)
        self.flush_frames = flush_frames
        self._sizes = {d: len(c) for d, c in self.coords.items()}
        self._time = np.empty(64)
        self._data: dict[str, np.ndarray] = {}
        self._static: dict[str, tuple] = {}
        self._static_coords: dict[str, tuple] = {}
        self.n_frames = 0
        self._flushed_frames = -1
        self._last_flush = -math.inf
        self._write_cost = 0.0
        self.status, self.stop_reason = RUNNING, ("the run was going on when this file was written "
                                                  "(if it stays so, the run was killed or crashed)")
        self.closed = False
        if self.tmp_path is not None and self.tmp_path.exists():
            self.tmp_path.unlink()
        self.flush()

    @property
    def last_time(self) -> float:
        """Time of the last frame appended [s] (NaN before the first)."""
        return float(self._time[self.n_frames - 1]) if self.n_frames else float("nan")

    # ---- writing
    def _shape(self, name):
        dims = self.variables[name][0]
        if all(d in self._sizes for d in dims):
            return tuple(self._sizes[d] for d in dims)
        return None

    def append(self, time: float, values: dict) -> None:
        """Add one frame at ``time`` [s]; a variable missing from ``values`` is NaN there.

        Raises ``ValueError`` for an unknown name or a value of the wrong shape.
        """
        if self.closed:
            raise ValueError(f"ResultsWriter({self.path}): append after close")
        n = self.n_frames
        if n == len(self._time):
            self._time = np.concatenate([self._time, np.empty(n)])
            for k, a in self._data.items():
                self._data[k] = np.concatenate([a, np.full_like(a, np.nan)])
        self._time[n] = float(time)
        for name, value in values.items():
            if name not in self.variables:
                raise ValueError(f"ResultsWriter.append: unknown variable {name!r} (not in the "
                                 f"variable spec: {', '.join(self.variables)})")
            v = np.asarray(value, dtype=float)
            dims = self.variables[name][0]
            shape = self._shape(name)
            if shape is None:            # learn sizes of coordinate-less dims from the first value
                if v.ndim != len(dims):
                    raise ValueError(f"ResultsWriter.append: {name} has shape {v.shape}, expected "
                                     f"{len(dims)} dimensions {dims}")
                for d, s in zip(dims, v.shape):
                    self._sizes.setdefault(d, s)
                shape = self._shape(name)
            if v.shape != shape:
                raise ValueError(f"ResultsWriter.append: {name} has shape {v.shape}, expected "
                                 f"{shape} (dims {dims})")
            if name not in self._data:
                self._data[name] = np.full((len(self._time),) + shape, np.nan)
            self._data[name][n] = v
        self.n_frames = n + 1
        now = _time.monotonic()
        due = now - self._last_flush >= max(self.flush_interval, 20.0 * self._write_cost)
        if due or (self.flush_frames and self.n_frames - self._flushed_frames >= self.flush_frames):
            self.flush()

    def set_static(self, name: str, dims, data, units: str, long_name: str,
                   coords: dict | None = None) -> None:
        """A variable over its own dimensions, not ``time`` (surface maps at chosen times, the
        modal analysis over ``time_modes``), replaced when set again and written with the next
        flush; ``coords``: dimension -> (values, units, long_name) for the dimensions it brings."""
        data = np.asarray(data)
        if data.ndim != len(tuple(dims)):
            raise ValueError(f"ResultsWriter.set_static: {name} has {data.ndim} dimensions, "
                             f"expected {tuple(dims)}")
        self._static[name] = (tuple(dims), data, {"units": str(units), "long_name": str(long_name)})
        for d, (values, u, ln) in (coords or {}).items():
            self._static_coords[d] = (np.asarray(values), {"units": str(u), "long_name": str(ln)})

    def set_attrs(self, **attrs) -> None:
        """Add or replace global attributes (written with the next flush)."""
        self.attrs.update({k: _attr(v) for k, v in attrs.items()})

    def dataset(self):
        """The frames so far as an :class:`xarray.Dataset` (in memory)."""
        return self._dataset()

    def _dataset(self):
        import xarray as xr
        n = self.n_frames
        data_vars = {}
        for name, (dims, unit, long_name) in self.variables.items():
            if name in self._data:
                arr = self._data[name][:n]
            else:
                shape = self._shape(name)
                if shape is None:
                    continue            # never given and of unknown size
                arr = np.full((n,) + shape, np.nan)
            data_vars[name] = (("time",) + dims, arr, {"units": unit, "long_name": long_name})
        used = {d for dims, _, _ in self.variables.values() for d in dims}
        coords = {"time": ("time", self._time[:n].copy(), {"units": "s", "long_name": "simulated time"})}
        for d in used:
            if d in self.coords and d in self._sizes:
                coords[d] = (d, np.array(self.coords[d]))
        for name, (dims, arr, attrs_) in self._static.items():
            data_vars[name] = (dims, arr, attrs_)
            for d in dims:
                if d in self._static_coords:
                    values, c_attrs = self._static_coords[d]
                    coords[d] = (d, values, c_attrs)
                elif d in self.coords and d not in coords:
                    coords[d] = (d, np.array(self.coords[d]))
        attrs = dict(self.attrs)
        attrs.update(status=self.status, stop_reason=self.stop_reason, n_frames=n,
                     last_time=self.last_time)
        return xr.Dataset(data_vars, coords=coords, attrs=attrs)

    def flush(self) -> None:
        """Rewrite the file now (atomically) with every frame so far (nothing without a path)."""
        if self.path is None:
            self._flushed_frames = self.n_frames
            return
        t0 = _time.monotonic()
        ds = self._dataset()
        ds.to_netcdf(self.tmp_path, engine="h5netcdf")
        with open(self.tmp_path, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(self.tmp_path, self.path)
        self._flushed_frames = self.n_frames
        self._last_flush = _time.monotonic()
        self._write_cost = self._last_flush - t0

    def close(self, status: str = "completed", message: str = "", attrs: dict | None = None) -> Path:
        """Record why the run stopped (``status``, ``stop_reason`` attributes) and write the file."""
        if not self.closed:
            self.status, self.stop_reason = str(status), str(message)
            self.attrs.update({k: _attr(v) for k, v in (attrs or {}).items()})
            self.flush()
            self.closed = True
        return self.path

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, _traceback):
        if exc_type is None:
            self.close("completed", "")
        elif issubclass(exc_type, KeyboardInterrupt):
            self.close("interrupted", "interrupted (Ctrl-C)")
        else:
            self.close("failed", f"{exc_type.__name__}: {exc}")
        return False
