"""TOML text of petalsim's own files (scenarios): nested tables with end-of-line comments.

Keys and values are written by ``tomli-w`` (strings with its escaping, numbers, booleans); this
module adds only what tomli-w does not write: the end-of-line comments (each key's unit), a
header comment, and arrays kept on one line. Python's :mod:`tomllib` reads the result back.
"""
from __future__ import annotations

import math

import tomli_w

_ASSIGN = " = 0\n"


def _key(k: str) -> str:
    """A key, bare or quoted as tomli-w writes it."""
    return tomli_w.dumps({k: 0})[:-len(_ASSIGN)]


def format_value(v) -> str:
    """One TOML value: ``'500.0'``, ``'"servo"'``, ``'[[0.0, 85.0], [5.0, 0.0]]'`` (arrays on one
    line, their scalars as tomli-w writes them)."""
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(format_value(x) for x in v) + "]"
    if isinstance(v, float) and not math.isfinite(v):
        raise ValueError(f"TOML cannot hold the non-finite float {v!r}")
    if isinstance(v, (bool, int, float, str)):
        return tomli_w.dumps({"v": v})[len("v = "):-1]
    raise TypeError(f"cannot write {type(v).__name__} {v!r} as a TOML value")


def dumps(data: dict, comments: dict | None = None, header: str = "") -> str:
    """TOML text of a nested dict; ``comments`` maps a dotted key path to an end-of-line comment."""
    comments = comments or {}
    out = [f"# {line}".rstrip() for line in header.splitlines()] if header else []

    def emit(table: dict, path: tuple[str, ...]):
        scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
        subtables = {k: v for k, v in table.items() if isinstance(v, dict)}
        if path and (scalars or not subtables):
            if out:
                out.append("")
            out.append("[" + ".".join(_key(p) for p in path) + "]")
        for k, v in scalars.items():
            line = f"{_key(k)} = {format_value(v)}"
            c = comments.get(".".join(path + (k,)))
            out.append(f"{line}  # {c}" if c else line)
        for k, v in subtables.items():
            emit(v, path + (k,))

    emit(data, ())
    return "\n".join(out) + "\n"
