"""The sweep file: base scenario, fields set for every point, axes and random draws, metrics;
validated into a :class:`SweepSpec` of :class:`Point` objects before anything runs."""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ... import units
from ...errors import InputError
from ...schema import read_toml, schema_fields
from ..presets import PRESETS
from ..scenario import Scenario
from ..summary import DEFAULT_METRICS, METRICS

#: the keys of a sweep file
_TOP_KEYS = ("base", "name", "description", "set", "axes", "random", "metrics", "rank")



# ---- the sweep file --------------------------------------------------------------------------
@dataclass
class Point:
    """One point: its index in the grid, its scenario (None if refused) or the refusal."""
    index: tuple
    scenario: object = None
    error: str = ""

    @property
    def point_id(self) -> str:
        return "" if self.scenario is None else hashlib.sha256(self.scenario.to_toml().encode()).hexdigest()


@dataclass
class SweepSpec:
    """A validated sweep: ``axes`` (dotted field -> list of values as given), their coordinates
    (display units, and the unit), random draws, metrics, and every point."""
    name: str
    description: str
    base: object
    set: dict
    axes: dict
    coords: dict                   # dim -> (values, unit)
    random_fields: dict            # field -> (draws, unit)
    n_samples: int
    metrics: tuple
    rank: str
    points: list = field(default_factory=list)
    text: str = ""

    @property
    def dims(self) -> tuple:
        return tuple(self.axes) + (("sample",) if self.n_samples else ())

    @property
    def shape(self) -> tuple:
        return tuple(len(v) for v in self.axes.values()) + ((self.n_samples,) if self.n_samples else ())


def _nested(dotted: dict) -> dict:
    out: dict = {}
    for key, v in dotted.items():
        parts = key.split(".")
        d = out
        for p in parts[:-1]:
            d = d.setdefault(p, {})
        d[parts[-1]] = v
    return out


def _units_of():
    return {f.path: f.unit for f in schema_fields(Scenario, collapse=False)}


def _lookup(d: dict, dotted: str):
    for p in dotted.split("."):
        if not isinstance(d, dict) or p not in d:
            return None
        d = d[p]
    return d


def _one_line(msg) -> str:
    return " ".join(str(msg).split())


def _check_field(where: str, key) -> str:
    if not isinstance(key, str) or not key or any(not p for p in key.split(".")):
        raise InputError(f"{where}: {key!r} is not a dotted scenario field name (e.g. \"elastic.stiffness\")")
    return key


def _apply(base, where, dotted: dict):
    try:
        return base.updated(_nested(dotted))
    except InputError as exc:
        raise InputError(f"{where}: {_one_line(exc)}") from None


def _display_number(where, v, unit):
    """A number in the field's display unit ``unit``, or a string with its own unit converted to it."""
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise InputError(f"{where}: expected a number or a string with a unit, got {v!r}")
    if isinstance(v, str):
        if not unit:
            raise InputError(f"{where}: the field has no unit; give a number, got {v!r}")
        v = units.from_si(units.to_si(v, unit, name=where), unit)
    return v


def _axis_values(where, spec, unit, base_value):
    if isinstance(spec, list):
        if not spec:
            raise InputError(f"{where}: an axis needs at least one value, got []")
        return spec
    if isinstance(spec, dict):
        keys = set(spec)
        if keys != {"start", "stop", "num"}:
            raise InputError(f"{where}: a range is {{start, stop, num}}, got keys {', '.join(map(str, spec))}")
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise InputError(f"{where}.num: must be an integer >= 1, got {num!r}")
        ends = [_display_number(f"{where}.{k}", spec[k], unit) for k in ("start", "stop")]
        vals = np.linspace(float(ends[0]), float(ends[1]), num)
        if isinstance(base_value, int) and not isinstance(base_value, bool):
            if not np.allclose(vals, np.round(vals)):
                raise InputError(f"{where}: an integer field's range must give whole numbers, got "
                                 f"{', '.join(f'{x:g}' for x in vals)}")
            return [int(round(x)) for x in vals]
        return [float(x) for x in vals]
    raise InputError(f"{where}: expected a list of values or a {{start, stop, num}} range, got {spec!r}")


def _draws(where, spec, unit, n, rng):
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in ("uniform", "normal"):
        raise InputError(f"{where}: expected {{uniform = [low, high]}} or {{normal = [mean, std]}}, got {spec!r}")
    (dist, args), = spec.items()
    if not isinstance(args, list) or len(args) != 2:
        raise InputError(f"{where}.{dist}: expected a list of 2 values, got {args!r}")
    vals = [float(_display_number(f"{where}.{dist}[{i}]", v, unit)) for i, v in enumerate(args)]
    if dist == "uniform":
        if not vals[0] <= vals[1]:
            raise InputError(f"{where}.uniform: low must be <= high, got {vals[0]:g} > {vals[1]:g}")
        return rng.uniform(vals[0], vals[1], n)
    if not vals[1] >= 0:
        raise InputError(f"{where}.normal: the standard deviation must be >= 0, got {vals[1]:g}")
    return rng.normal(vals[0], vals[1], n)


def load_sweep(source, root=None) -> SweepSpec:
    """Read and validate a sweep (a TOML file, or a dict of its content; ``base`` paths are
    relative to the file, or to ``root`` / the working folder for a dict). Every point's
    scenario is built here. Raises InputError (one line naming the field) for a bad sweep."""
    from ..inputs import resolve_scenario
    if isinstance(source, dict):
        data, src, root = source, "sweep", Path(root or ".")
        text = ""
    else:
        path = Path(source)
        text, data = read_toml(path, "sweep")
        src, root = str(path), path.parent
    for key in data:
        if key not in _TOP_KEYS:
            raise InputError(f"{_one_line(repr(key))}: unknown key in the sweep file; allowed: {', '.join(_TOP_KEYS)}")
    if "base" not in data:
        raise InputError("base: required: a preset name or a scenario file (petalsim presets)")
    base_name = data["base"]
    if not isinstance(base_name, str):
        raise InputError(f"base: expected a preset name or a scenario file, got {base_name!r}")
    target = base_name if base_name in PRESETS else str(root / base_name)
    try:
        base = resolve_scenario(target)
    except InputError as exc:
        raise InputError(f"base: {_one_line(exc)}") from None
    for tbl in ("set", "axes", "random"):
        if tbl in data and not isinstance(data[tbl], dict):
            raise InputError(f"{tbl}: expected a table, got {data[tbl]!r}")
    for k in ("name", "description"):
        if k in data and not isinstance(data[k], str):
            raise InputError(f"{k}: expected a string, got {data[k]!r}")
    units_of = _units_of()
    sets = {_check_field(f"set.{k}", k): v for k, v in data.get("set", {}).items()}
    base = _apply(base, "set", sets)
    base_dict = base.to_dict()
    axes, coords = {}, {}
    for key, spec in data.get("axes", {}).items():
        where = f"axes.{_check_field('axes', key)}"
        vals = _axis_values(where, spec, units_of.get(key), _lookup(base_dict, key))
        shown = []
        for i, v in enumerate(vals):
            sc = _apply(base, f"{where}[{i}]", {key: v})      # each value valid on its own
            shown.append(_lookup(sc.to_dict(), key))
        if all(isinstance(s, (int, float, str, bool)) for s in shown):
            cvals = shown
        else:
            cvals = [json.dumps(s) for s in shown]
        if len(set(map(str, cvals))) != len(cvals):
            raise InputError(f"{where}: the values must differ, got {', '.join(map(str, cvals))}")
        axes[key], coords[key] = vals, (cvals, units_of.get(key) or "")
    rnd = dict(data.get("random", {}))
    n_samples, random_fields = 0, {}
    if rnd:
        n, seed = rnd.pop("n", None), rnd.pop("seed", None)
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise InputError(f"random.n: required, an integer >= 1 (number of draws), got {n!r}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise InputError(f"random.seed: required, an integer >= 0, got {seed!r}")
        if not rnd:
            raise InputError("random: give at least one field, e.g. \"elastic.stiffness\" = {uniform = [20, 40]}")
        rng = np.random.default_rng(seed)
        for key, spec in rnd.items():
            where = f"random.{_check_field('random', key)}"
            if key in axes:
                raise InputError(f"{where}: also an axis; a field is either an axis or random")
            bv = _lookup(base_dict, key)
            if not isinstance(bv, float):
                raise InputError(f"{where}: only a number field (a quantity) can be drawn at random, "
                                 f"the scenario has {bv!r} there")
            random_fields[key] = ([float(x) for x in _draws(where, spec, units_of.get(key), n, rng)],
                                  units_of.get(key) or "")
        n_samples = n
    metrics = data.get("metrics", list(DEFAULT_METRICS))
    if not isinstance(metrics, list) or not metrics or not all(isinstance(m, str) for m in metrics):
        raise InputError(f"metrics: expected a non-empty list of metric names, got {metrics!r}")
    for i, m in enumerate(metrics):
        if m not in METRICS:
            raise InputError(f"metrics[{i}]: unknown metric {m!r}; the metrics are {', '.join(METRICS)}")
    if len(set(metrics)) != len(metrics):
        raise InputError(f"metrics: listed twice: {', '.join(sorted({m for m in metrics if metrics.count(m) > 1}))}")
    rank = data.get("rank", "q0_deformation_peak" if "q0_deformation_peak" in metrics else metrics[0])
    if rank not in metrics:
        raise InputError(f"rank: must be one of the metrics ({', '.join(metrics)}), got {rank!r}")
    spec = SweepSpec(data.get("name", Path(src).stem if src != "sweep" else "sweep"),
                     data.get("description", ""), base, sets, axes, coords, random_fields,
                     n_samples, tuple(metrics), rank, text=text)
    keys = list(axes)
    for index in np.ndindex(*spec.shape):
        over = {k: axes[k][i] for k, i in zip(keys, index)}
        if n_samples:
            over.update({k: v[0][index[-1]] for k, v in random_fields.items()})
        try:
            spec.points.append(Point(index, base.updated(_nested(over))))
        except InputError as exc:
            spec.points.append(Point(index, None, f"scenario refused: {_one_line(exc)}"))
    return spec
