"""Typed, unit-aware configuration schemas: fields, units, checks and the TOML round trip (one mechanism; long for its checks' messages).

A schema is a tree of frozen dataclasses whose fields are declared with :func:`param`: the field's
type, default, display unit, constraint and doc string are the single source for parsing,
validation, :meth:`Document.to_toml` and the schema listing (:func:`schema_fields`,
:func:`format_schema`). Nothing here knows what the fields mean; the F-DST scenario
(:mod:`petalsim.fdst.scenario`) is one such schema.

Rules of the TOML form: a quantity is a plain number in the field's display unit, or a string
with its own unit (``"0.5 m"``, ``"85 deg"``), converted to SI by :func:`petalsim.units.to_si`;
unknown keys are errors; every error is one :class:`~petalsim.errors.InputError` line naming the
full field path, the bad value and what is allowed. A dataclass may define ``_check(path)`` for
cross-field checks, ``_unknown`` (the message for an unknown key) and ``_schema_rows(path,
default)`` (its rows in a collapsed listing).
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
import typing
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path

from . import units
from .errors import InputError
from .io import toml_writer

__all__ = ["Constraint", "Range", "Choice", "POSITIVE", "NON_NEGATIVE", "Param", "param", "si",
           "show", "Document", "load", "SchemaField", "schema_fields", "same_rows", "format_schema"]


# ---- constraints (bounds in display units) -------------------------------------------------
class Constraint:
    def ok(self, v, unit) -> bool:
        raise NotImplementedError

    def text(self, unit) -> str:
        raise NotImplementedError


def _u(unit):
    return "" if not unit or unit == "1" else f" {unit}"


@dataclass(frozen=True)
class Range(Constraint):
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False

    def ok(self, v, unit) -> bool:
        lo = self.lo if unit is None else units.to_si(self.lo, unit) if math.isfinite(self.lo) else self.lo
        hi = self.hi if unit is None else units.to_si(self.hi, unit) if math.isfinite(self.hi) else self.hi
        return (lo < v if self.lo_open else lo <= v) and (v < hi if self.hi_open else v <= hi)

    def text(self, unit) -> str:
        if math.isinf(self.hi):
            return f"{'>' if self.lo_open else '>='} {self.lo:g}{_u(unit)}"
        if math.isinf(self.lo):
            return f"{'<' if self.hi_open else '<='} {self.hi:g}{_u(unit)}"
        return (f"in {'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}"
                f"{')' if self.hi_open else ']'}{_u(unit)}")


POSITIVE = Range(0.0, lo_open=True)
NON_NEGATIVE = Range(0.0)


@dataclass(frozen=True)
class Choice(Constraint):
    values: tuple

    def ok(self, v, unit) -> bool:
        return v in self.values

    def text(self, unit) -> str:
        return "one of " + ", ".join(repr(v) for v in self.values)


@dataclass(frozen=True)
class Param:
    """Schema metadata of one field: display unit (quantities), constraint and doc string."""
    doc: str
    unit: str | None = None          # display unit; a tuple of units for table columns
    check: Constraint | None = None
    empty_ok: bool = False           # a list of numbers that may be empty


def param(default=MISSING, *, doc: str, unit=None, check=None, factory=MISSING, empty_ok=False):
    return field(default=default, default_factory=factory,
                 metadata={"param": Param(doc=doc, unit=unit, check=check, empty_ok=empty_ok)})


def si(value, unit):
    """A default written in display units, stored in SI."""
    return units.to_si(value, unit)


# ---- machinery -----------------------------------------------------------------------------
def _join(path, name):
    return f"{path}.{name}" if path else name


def show(value, unit) -> str:
    """An SI value shown in ``unit``: ``show(0.005, 'mm') == '5 mm'``."""
    try:
        v = units.from_si(value, unit)
    except ValueError:
        v = value / units.parse_unit(unit)[0]
    return f"{v:g}{_u(unit)}"


_HINTS: dict[type, dict] = {}


def _hints(cls):
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _is_dataclass_type(t):
    return isinstance(t, type) and dataclasses.is_dataclass(t)


def _optional_of(t):
    args = typing.get_args(t)
    if type(None) in args:
        rest = [a for a in args if a is not type(None)]
        return rest[0] if len(rest) == 1 else None
    return None


def _parse(cls, data, path, default_obj):
    if not isinstance(data, dict):
        raise InputError(f"{path or 'scenario'}: expected a table, got {data!r}")
    names = [f.name for f in fields(cls)]
    for key in data:
        if key not in names:
            key = key if len((key + '.').splitlines()) == 1 else repr(key)   # one line, always
            hint = getattr(cls, "_unknown", None)
            if isinstance(hint, str):
                raise InputError(f"{_join(path, key)}: {hint}")
            raise InputError(f"{_join(path, key)}: unknown key; allowed keys in "
                             f"{'[' + path + ']' if path else 'the top level'}: {', '.join(names)}")
    hints, kwargs = _hints(cls), {}
    for f in fields(cls):
        p, meta = _join(path, f.name), f.metadata["param"]
        dflt = (getattr(default_obj, f.name) if default_obj is not None else
                f.default if f.default is not MISSING else
                f.default_factory() if f.default_factory is not MISSING else MISSING)
        if f.name not in data:
            if dflt is MISSING:
                raise InputError(f"{p}: missing required field ({meta.doc}{', in ' + meta.unit if meta.unit else ''})")
            kwargs[f.name] = dflt
        else:
            kwargs[f.name] = _parse_value(hints[f.name], data[f.name], p, meta, dflt)
    try:
        return cls(**kwargs)
    except InputError as exc:
        raise InputError(_reprefix(str(exc), path)) from None


def _reprefix(msg, path):
    # OrthotropicPly reports "ply.<field>"; name the scenario path instead
    return f"{path}.{msg[4:]}" if msg.startswith("ply.") and path else msg


def _parse_value(t, v, p, meta, dflt):
    opt = _optional_of(t)
    if opt is not None:
        return _parse(opt, v, p, dflt if dflt not in (None, MISSING) else None)
    if _is_dataclass_type(t):
        return _parse(t, v, p, None if dflt is MISSING else dflt)
    if t is bool:
        if not isinstance(v, bool):
            raise InputError(f"{p}: expected true or false, got {v!r}")
        return v
    if t is int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise InputError(f"{p}: expected an integer, got {v!r}")
        return v
    if t is str:
        if not isinstance(v, str):
            raise InputError(f"{p}: expected a string{_choices(meta)}, got {v!r}")
        return v
    if t is float:
        return units.to_si(v, meta.unit, name=p)
    origin, args = typing.get_origin(t), typing.get_args(t)
    if origin is tuple and args == (float, ...):
        items = v if isinstance(v, list) else [v]
        if not items and not meta.empty_ok:
            raise InputError(f"{p}: expected a value or a non-empty list, got []")
        return tuple(units.to_si(x, meta.unit, name=f"{p}[{i}]" if isinstance(v, list) else p)
                     for i, x in enumerate(items))
    if origin is tuple and all(a is float for a in args):
        if not isinstance(v, list) or len(v) != len(args):
            raise InputError(f"{p}: expected a list of {len(args)} numbers, got {v!r}")
        return tuple(units.to_si(x, meta.unit, name=f"{p}[{i}]") for i, x in enumerate(v))
    if origin is tuple and args[-1] is ... and typing.get_origin(args[0]) is tuple:
        ncol = len(typing.get_args(args[0]))
        if not isinstance(v, list):
            raise InputError(f"{p}: expected a list of [{', '.join(meta.unit)}] rows, got {v!r}")
        rows = []
        for i, row in enumerate(v):
            if not isinstance(row, list) or len(row) != ncol:
                raise InputError(f"{p}[{i}]: expected a row [{', '.join(meta.unit)}] of {ncol} "
                                 f"values, got {row!r}")
            rows.append(tuple(units.to_si(x, u, name=f"{p}[{i}][{j}]")
                              for j, (x, u) in enumerate(zip(row, meta.unit))))
        return tuple(rows)
    raise TypeError(f"schema: no parser for {t!r} at {p}")      # a bug in the schema, not input


def _choices(meta):
    return f" ({meta.check.text(None)})" if isinstance(meta.check, Choice) else ""


def _validate(obj, path):
    """Check every field's constraint, then each dataclass's own cross-field ``_check``."""
    hints = _hints(type(obj))
    for f in fields(obj):
        v, meta, p = getattr(obj, f.name), f.metadata["param"], _join(path, f.name)
        t = hints[f.name]
        if dataclasses.is_dataclass(v):
            _validate(v, p)
            continue
        if v is None:
            if _optional_of(t) is None:
                raise InputError(f"{p}: required, got None")
            continue
        if _optional_of(t) is not None or _is_dataclass_type(t):
            raise InputError(f"{p}: expected a {_optional_of(t) or t} table, got {v!r}")
        _check_type(t, v, p)
        if meta.check is None:
            continue
        vals = [v] if not isinstance(v, tuple) else list(v)
        unit = meta.unit if isinstance(meta.unit, str) else None
        for i, x in enumerate(vals):
            if not meta.check.ok(x, None if isinstance(meta.check, Choice) else unit):
                where = p if not isinstance(v, tuple) else f"{p}[{i}]"
                shown = repr(x) if isinstance(x, str) else (show(x, unit) if unit else f"{x!r}")
                raise InputError(f"{where}: must be {meta.check.text(unit)}, got {shown}")
    check = getattr(obj, "_check", None)
    if check is not None:
        try:
            check(path)
        except InputError as exc:
            raise InputError(_reprefix(str(exc), path)) from None


def _check_type(t, v, p):
    ok = {bool: lambda x: isinstance(x, bool),
          int: lambda x: isinstance(x, int) and not isinstance(x, bool),
          str: lambda x: isinstance(x, str),
          float: lambda x: isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)}
    if t in ok:
        if not ok[t](v):
            raise InputError(f"{p}: expected {t.__name__}, got {v!r}")
        return
    if not isinstance(v, tuple):
        raise InputError(f"{p}: expected a tuple, got {v!r}")


def _to_dict(obj) -> dict:
    out, hints = {}, _hints(type(obj))
    for f in fields(obj):
        v, meta = getattr(obj, f.name), f.metadata["param"]
        if v is None:
            continue
        if dataclasses.is_dataclass(v):
            out[f.name] = _to_dict(v)
        elif hints[f.name] is float:
            out[f.name] = _display(v, meta.unit)
        elif isinstance(v, tuple):
            if isinstance(meta.unit, tuple):
                out[f.name] = [[_display(x, u) for x, u in zip(row, meta.unit)] for row in v]
            elif typing.get_args(hints[f.name])[-1] is ... and len(v) == 1:
                out[f.name] = _display(v[0], meta.unit)
            else:
                out[f.name] = [_display(x, meta.unit) for x in v]
        else:
            out[f.name] = v
    return out


def _display(si, unit):
    """A float in the display unit that reads back bit-identical, else a string in SI units."""
    try:
        return units.from_si(si, unit)
    except ValueError:
        return f"{si!r} {units.si_unit(units.parse_unit(unit)[1])}"


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


# ---- schema listing ------------------------------------------------------------------------
@dataclass(frozen=True)
class SchemaField:
    path: str
    type: str
    default: str
    unit: str
    constraint: str
    doc: str


def _type_name(t, meta):
    if t is float:
        return units.dimension_name(units.parse_unit(meta.unit)[1]) if meta.unit != "1" else "number"
    if t in (int, bool, str):
        return {int: "integer", bool: "boolean", str: "string"}[t]
    args = typing.get_args(t)
    if isinstance(meta.unit, tuple):
        return "table of rows [" + ", ".join(meta.unit) + "]"
    if args and args[-1] is ...:
        return "number or list"
    return f"list of {len(args)} numbers"


def _fmt_default(v, t, meta):
    if v is MISSING:
        return "(required)"
    if v is None:
        return "(none)"
    return toml_writer.format_value(_to_dict_value(v, t, meta))


def _to_dict_value(v, t, meta):
    if t is float:
        return _display(v, meta.unit)
    if isinstance(v, tuple):
        if isinstance(meta.unit, tuple):
            return [[_display(x, u) for x, u in zip(r, meta.unit)] for r in v]
        if typing.get_args(t)[-1] is ... and len(v) == 1:
            return _display(v[0], meta.unit)
        return [_display(x, meta.unit) for x in v]
    return v


def schema_fields(cls, path="", default_obj=None, *, collapse=True) -> list[SchemaField]:
    """Every leaf field of the schema ``cls``: path, type, default, display unit, constraint, doc.

    With ``collapse``, a sub-table whose class defines ``_schema_rows(path, default)`` is listed by
    it (e.g. eight identical petals listed once).
    """
    out, hints = [], _hints(cls)
    for f in fields(cls):
        meta, t, p = f.metadata["param"], hints[f.name], _join(path, f.name)
        dflt = (getattr(default_obj, f.name) if default_obj is not None else
                f.default if f.default is not MISSING else
                f.default_factory() if f.default_factory is not MISSING else MISSING)
        sub = _optional_of(t) or (t if _is_dataclass_type(t) else None)
        if sub is not None:
            if collapse and hasattr(sub, "_schema_rows"):
                out += sub._schema_rows(p, dflt)
                continue
            out += schema_fields(sub, p, dflt if dataclasses.is_dataclass(dflt) else None, collapse=collapse)
            continue
        unit = meta.unit if isinstance(meta.unit, str) else ("[" + ", ".join(meta.unit) + "]" if meta.unit else "")
        out.append(SchemaField(p, _type_name(t, meta), _fmt_default(dflt, t, meta),
                               "" if unit == "1" else unit,
                               meta.check.text(None if unit == "1" else unit) if meta.check else "", meta.doc))
    return out


def same_rows(path, names, per_name: dict) -> list[SchemaField]:
    """One row per field for several tables of one class (``per_name``: name -> rows), listed as
    ``path.<first..last>.field``; a default that differs between them lists each group."""
    rows, first = [], per_name[names[0]]
    for i, base in enumerate(first):
        groups: dict[str, list[str]] = {}
        for n in names:
            groups.setdefault(per_name[n][i].default, []).append(n)
        default = base.default if len(groups) == 1 else "; ".join(
            f"{d} ({', '.join(ns)})" for d, ns in groups.items())
        rows.append(dataclasses.replace(base, path=f"{path}.<{names[0]}..{names[-1]}>.{base.path}",
                                        default=default))
    return rows


def format_schema(cls, title: str, markdown: bool = False) -> str:
    """The listing of schema ``cls`` (plain text, or a Markdown table) under ``title``."""
    rows = schema_fields(cls)
    head = (f"{title} (TOML). A plain number is in the unit shown; a string may "
            "carry its own unit (\"0.5 m\", \"85 deg\", \"1.48 rad\"). Unknown keys are errors.")
    if markdown:
        lines = [head, "", "| key | default | unit | allowed | meaning |", "|---|---|---|---|---|"]
        lines += [f"| `{r.path}` | `{r.default}` | {r.unit} | {r.constraint} | {r.doc} |" for r in rows]
        return "\n".join(lines) + "\n"
    w = max(len(r.path) for r in rows)
    lines = [head, ""]
    for r in rows:
        default = r.default + (f" {r.unit}" if r.unit and r.default[:1] not in "(\"" else "")
        lines.append(f"{r.path:<{w}}  = {default}")
        lines.append(f"{'':<{w}}    {r.type}{'; ' + r.constraint if r.constraint else ''}. {r.doc}")
    return "\n".join(lines) + "\n"


# ---- the root of a schema ------------------------------------------------------------------
class Document:
    """Mixin for the root dataclass of a schema: validation on construction, dict/TOML round trip.

    A subclass may override :meth:`_toml_header` (the comment at the top of its TOML form).
    """

    def __post_init__(self):
        _validate(self, "")

    @classmethod
    def from_dict(cls, data: dict):
        """Parse and validate a TOML-like dict (display units or unit strings)."""
        return _parse(cls, data, "", None)

    @classmethod
    def from_toml(cls, text: str, source: str = "<string>"):
        return cls.from_dict(parse_toml(text, source))

    def to_dict(self) -> dict:
        """The TOML form: display units, every field explicit."""
        return _to_dict(self)

    def _toml_header(self) -> str:
        return ""

    def to_toml(self) -> str:
        """TOML text that :meth:`from_toml` reads back to an equal object."""
        comments = {f.path: f.unit or None for f in schema_fields(type(self), collapse=False)}
        return toml_writer.dumps(self.to_dict(), comments, self._toml_header())

    def save(self, path) -> Path:
        path = Path(path)
        path.write_text(self.to_toml())
        return path

    def updated(self, overrides: dict):
        """A new, validated object with ``overrides`` (a nested TOML-like dict) merged in."""
        return type(self).from_dict(_merge(self.to_dict(), overrides))


def parse_toml(text: str, source: str = "<string>") -> dict:
    """The content of TOML ``text``; InputError (one line naming ``source``) if it is not TOML."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{source}: invalid TOML: {' '.join(str(exc).split())}") from None


def read_toml(path, kind: str = "TOML") -> tuple[str, dict]:
    """``(text, content)`` of the TOML file ``path`` (a ``kind`` file); InputError (one line
    naming the file) if it cannot be read or is not TOML."""
    p = Path(path)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise InputError(f"{path}: no such {kind} file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, not a TOML file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read: {' '.join(str(exc).split())}") from None
    return text, parse_toml(text, str(path))


def load(cls, path, kind: str = "TOML"):
    """Read and validate a TOML file (a ``kind`` file) of schema ``cls``. Raises InputError (one line) on any problem."""
    return cls.from_dict(read_toml(path, kind)[1])
