"""Property test of scenario validation, through the CLI: >= 2000 random scenario TOML files.

Every drawn file is either valid or broken in exactly ONE field (a valid file, possibly with a
neighbouring valid change, plus one bad value):

* wrong type (a string for a number, a float for an integer, a table for a value, ...),
* wrong unit (another dimension, an unknown unit, a string without a unit, a unit on a plain
  number) or a value out of its range (also nan / inf, which TOML allows),
* an unknown key in any table, an unknown petal name,
* a list of the wrong length (hinge_fractions, ply_angles, servo.table rows),
* contradicting fields: every cross-field check of the scenario validation (center octagon vs
  aperture, hub vs the octagon's apothem, increasing hinge fractions, hinge points on mesh
  nodes, even subdivisions, laminate.material vs laminate.custom, ply_angles vs n_plies,
  |nu12| < sqrt(E1/E2), the servo table's rows, its first angle vs the servo petals' fold
  angles, dt <= t_end).

A broken file goes through ``petalsim run FILE --out DIR --save-scenario FILE2`` (``main``, in
process): exit code 2, nothing on stdout, exactly one line on stderr naming the broken field
(its dotted path, or the key), equal to ``ps.load_scenario``'s ``InputError``, and nothing
written (no DIR, no FILE2).

A valid file: ``ps.load_scenario`` returns every drawn value in SI (rel. 1e-12 against the
conversion factors of the table below, which ``test_field_table_is_the_schema`` checks against
``petalsim schema`` and the defaults), and ``petalsim run FILE --save-scenario FILE2`` writes a
scenario that reads back equal. Valid files always carry a coarse mesh (4 or 8 x 1 or 2
elements per sub-mirror); every 5th valid file (a deterministic subset, >= 100 files) is also
built into the multibody model without integrating (``petalsim.fdst.model.build_model`` and
``System.compile``, ~0.1 s each): the folded start satisfies every constraint (residual
<= 1e-9 m) and the model's fold angles are the scenario's, bit for bit.

Three cases the fuzzing found were bugs, now fixed and kept as tests at the end: names
outside the Basic Multilingual Plane (written as surrogate pairs, unreadable TOML), a geometry
that validated but could not be meshed (a tiny hub, a center octagon nearly as large as the
aperture: now refused at validation, and any mesh the element cannot take refused before
anything is written), and unknown keys holding a line break other than newline (the error
spanned several lines). The valid draws now cover those regions too.
Counts (derandomized, the same files every run): 520 valid, 150 broken for each of the 8 kinds
of break and 20 for each of the 19 contradictions: 2100 files; each fuzz test counts the cases
it ran and asserts its own minimum (>= 2000 in all, >= 100 built).
"""
from __future__ import annotations

import collections
import contextlib
import dataclasses
import io
import json
import math
import re
import shutil

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import petalsim as ps
from petalsim.cli import main

PETALS = tuple(f"A{k}" for k in range(1, 9))
DEG = math.pi / 180.0
INF = math.inf

# ---- units: SI factor and dimension --------------------------------------------------------
UNITS = {
    "mm": (1e-3, "length"), "m": (1.0, "length"), "cm": (1e-2, "length"), "um": (1e-6, "length"),
    "nm": (1e-9, "length"),
    "kg": (1.0, "mass"), "g": (1e-3, "mass"),
    "s": (1.0, "time"), "ms": (1e-3, "time"), "min": (60.0, "time"),
    "deg": (DEG, "angle"), "rad": (1.0, "angle"), "mrad": (1e-3, "angle"), "arcmin": (DEG / 60, "angle"),
    "GPa": (1e9, "modulus"), "MPa": (1e6, "modulus"), "kPa": (1e3, "modulus"), "Pa": (1.0, "modulus"),
    "kg/m^3": (1.0, "density"), "g/cm^3": (1e3, "density"),
    "N mm/deg": (1e-3 / DEG, "stiffness"), "N m/rad": (1.0, "stiffness"), "mN m/rad": (1e-3, "stiffness"),
    "N mm s/deg": (1e-3 / DEG, "damping"), "N m s/rad": (1.0, "damping"),
    "deg/s": (DEG, "rate"), "rad/s": (1.0, "rate"),
    "N m": (1.0, "torque"), "N": (1.0, "force"), "m/s": (1.0, "velocity"),
    "Hz": (1.0, "frequency"), "1/s": (1.0, "frequency"),
}


def factor(unit):
    return 1.0 if unit == "1" else UNITS[unit][0]


def same_dim(unit):
    return [u for u, (_, d) in UNITS.items() if d == UNITS[unit][1]]


def other_dim(unit):
    return [u for u, (_, d) in UNITS.items() if d != UNITS[unit][1]]


# ---- the field table (display units; reference: `petalsim schema`) ------------------------
@dataclasses.dataclass(frozen=True)
class F:
    kind: str                      # float, int, str, choice, bool, pair, angles, table
    unit: str | None = None        # display unit of a quantity ("1": a plain number)
    default: object = None         # in display units; None: required / no default
    lo: float = -INF
    hi: float = INF
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = ()

    @property
    def ranged(self):
        return math.isfinite(self.lo) or math.isfinite(self.hi)


POS = dict(lo=0.0, lo_open=True)
NONNEG = dict(lo=0.0)
SPEC = {
    "name": F("str", default="scenario"),
    "description": F("str", default=""),
    "support": F("choice", default="center-fixed", choices=("center-fixed", "free-floating")),
    "geometry.aperture_radius": F("float", "mm", 500.0, **POS),
    "geometry.focal_length": F("float", "mm", 1000.0, **POS),
    "geometry.center_circumdiameter": F("float", "mm", 350.0, **POS),
    "geometry.hinge_fractions": F("pair", "1", (0.25, 0.75), lo=0.0, hi=1.0),
    "geometry.shaft_length": F("float", "mm", 400.0, **POS),
    "geometry.satellite_edge": F("float", "mm", 100.0, **POS),
    "geometry.hub_radius": F("float", "mm", 30.0, **POS),
    "mass.satellite": F("float", "kg", 1.33, **POS),
    "mass.shaft": F("float", "kg", 0.05, **NONNEG),
    "mass.hinge_bracket": F("float", "kg", 2e-4, **POS),
    "mass.hub": F("float", "kg", 0.0, **NONNEG),
    "laminate.material": F("choice", default="T300/5208", choices=("T300/5208", "custom")),
    "laminate.custom.E1": F("float", "GPa", **POS),
    "laminate.custom.E2": F("float", "GPa", **POS),
    "laminate.custom.G12": F("float", "GPa", **POS),
    "laminate.custom.G13": F("float", "GPa", **POS),
    "laminate.custom.G23": F("float", "GPa", **POS),
    "laminate.custom.nu12": F("float", "1"),
    "laminate.custom.density": F("float", "kg/m^3", **POS),
    "laminate.ply_thickness": F("float", "mm", 0.125, **POS),
    "laminate.n_plies": F("int", None, 16, lo=1),
    "laminate.ply_angles": F("angles", "deg", (90.0,), lo=-180.0, hi=180.0),
    "laminate.center_reference_angle": F("float", "deg", 0.0, lo=-180.0, hi=180.0),
    "laminate.structural_damping": F("float", "s", 1e-4, **NONNEG),
    "mesh.center_n": F("int", None, 4, lo=2),
    "mesh.center_n_radial": F("int", None, 6, lo=1),
    "mesh.center_grading": F("float", "1", 1.3 ** 6, lo=1.0, hi=20.0),
    "mesh.petal_n_radial": F("int", None, 6, lo=1),
    "mesh.petal_n_circ": F("int", None, 8, lo=2),
    "mesh.petal_grading": F("float", "1", 1.3 ** 6, lo=1.0, hi=20.0),
    "mesh.hinge_grading": F("float", "1", 1.0, lo=1.0, hi=20.0),
    "mesh.quadrature": F("int", None, 3, lo=3, hi=8),
    "mesh.membrane": F("choice", default="assumed", choices=("assumed", "compatible")),
    "mesh.membrane_stabilization": F("float", "1", 0.1, lo=0.0, hi=1.0, lo_open=True),
    "petals.<A1..A8>.fold": F("choice", choices=("forward", "backward")),
    "petals.<A1..A8>.fold_angle": F("float", "deg", 85.0, lo=0.0, hi=180.0, lo_open=True, hi_open=True),
    "petals.<A1..A8>.drive": F("choice", default="hold", choices=("elastic", "servo", "hold")),
    "petals.<A1..A8>.start_time": F("float", "s", 0.0, **NONNEG),
    "petals.<A1..A8>.method": F("choice", default="ancf-shell", choices=("ancf-shell", "ancf-plate", "hcm")),
    "elastic.stiffness": F("float", "N mm/deg", 30.0, **POS),
    "elastic.damping": F("float", "N mm s/deg", 25.0, **NONNEG),
    "elastic.free_angle_offset": F("float", "deg", 0.0, lo=0.0, hi=180.0, hi_open=True),
    "elastic.latch": F("bool", default=True),
    "elastic.release_time": F("float", "ms", 5.0, lo=0.0, hi=1000.0),
    "servo.law": F("choice", default="cycloidal", choices=("cycloidal", "poly345", "poly4567", "constant-rate", "table")),
    "servo.duration": F("float", "s", 85.0 / 15.0, **POS),
    "servo.rate": F("float", "deg/s", 15.0, **POS),
    "servo.table": F("table", ("s", "deg"), ()),
    "servo.shaper": F("choice", default="none", choices=("none", "zv", "zvd", "ei")),
    "servo.shaper_frequency": F("float", "Hz", 4.0, **POS),
    "servo.shaper_damping": F("float", "1", 0.0, lo=0.0, hi=1.0, hi_open=True),
    "simulation.t_end": F("float", "s", 10.0, **POS),
    "simulation.dt": F("float", "s", 1e-3, **POS),
    "simulation.rho_inf": F("float", "1", 0.8, lo=0.0, hi=1.0),
    "simulation.step_control": F("choice", default="fixed", choices=("fixed", "adaptive")),
    "simulation.tolerance": F("float", "1", 1e-6, **POS),
    "simulation.linear_solver": F("choice", default="auto", choices=("auto", "superlu", "pardiso")),
    "simulation.reproducible": F("bool", default=False),
    "output.every": F("int", None, 10, lo=1),
    "output.vtu_every": F("int", None, 5, lo=0),
    "output.plots": F("bool", default=True),
    "hcm.n_modes": F("int", None, 12, lo=0, hi=200),
    "center.method": F("choice", default="ancf-shell", choices=("ancf-shell", "hcm")),
    "optics.enabled": F("bool", default=True),
    "optics.wavelength": F("float", "nm", 633.0, **POS),
    "optics.n_zernike": F("int", None, 36, lo=3, hi=105),
    "optics.psf": F("bool", default=False),
    "optics.pupil_samples": F("int", None, 128, lo=32, hi=512),
    "optics.map_times": F("angles", "s", (), **NONNEG),
    "modes.every": F("float", "s", 0.0, **NONNEG),
    "modes.at_angles": F("angles", "deg", (), lo=0.0, hi=180.0),
    "modes.count": F("int", None, 12, lo=1, hi=200),
}
TABLES = {  # table path -> its keys
    "": ["name", "description", "support", "geometry", "mass", "laminate", "mesh", "center", "petals",
         "elastic", "servo", "simulation", "output", "hcm", "optics", "modes"],
    "petals": list(PETALS),
}
for _p in SPEC:
    _head, _, _leaf = _p.rpartition(".")
    if _head:
        TABLES.setdefault(_head, []).append(_leaf)
TABLES["laminate"].insert(1, "custom")
PETAL_KEYS = TABLES.pop("petals.<A1..A8>")


def spec(path):
    """The field of a concrete path (``petals.A3.drive`` -> ``petals.<A1..A8>.drive``)."""
    return SPEC[re.sub(r"^petals\.A[1-8]\.", "petals.<A1..A8>.", path)]


def get(obj, path):
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


# ---- TOML text ------------------------------------------------------------------------------
def toml_str(s: str) -> str:
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else toml_str(k)


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return toml_str(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def dumps(doc: dict) -> str:
    lines = []

    def emit(table, keys):
        scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
        subs = {k: v for k, v in table.items() if isinstance(v, dict)}
        if keys and (scalars or not subs):
            lines.append("[" + ".".join(toml_key(k) for k in keys) + "]")
        lines.extend(f"{toml_key(k)} = {toml_value(v)}" for k, v in scalars.items())
        for k, v in subs.items():
            emit(v, keys + [k])

    emit(doc, [])
    return "\n".join(lines) + "\n"


def set_path(doc, path, value):
    *head, leaf = path.split(".")
    for k in head:
        doc = doc.setdefault(k, {})
    doc[leaf] = value


def del_path(doc, path):
    *head, leaf = path.split(".")
    for k in head:
        doc = doc.get(k, {})
    doc.pop(leaf, None)


def has_path(doc, path):
    *head, leaf = path.split(".")
    for k in head:
        doc = doc.get(k)
        if not isinstance(doc, dict):
            return False
    return leaf in doc


# ---- valid scenarios ------------------------------------------------------------------------
class Pick:
    """Many small choices from few hypothesis draws (64-bit integers, taken as needed): drawing a
    scenario costs ~10 draws instead of ~150, and still shrinks (zero is the simplest choice)."""

    def __init__(self, draw):
        self._draw, self._v, self._room = draw, 0, 1

    def below(self, n):
        if self._room < n:
            self._v, self._room = self._draw(st.integers(0, 2 ** 64 - 1)), 2 ** 64
        r, self._v, self._room = self._v % n, self._v // n, self._room // n
        return r

    def choice(self, seq):
        seq = tuple(seq)
        return seq[self.below(len(seq))]

    def integer(self, lo, hi):
        return lo + self.below(hi - lo + 1)

    def boolean(self):
        return self.below(2) == 1

    def uniform(self, lo=0.0, hi=1.0):
        return lo + (hi - lo) * (self.below(2 ** 30 + 1) / 2 ** 30)


def quantity(pk, unit, lo_si, hi_si, *, log=False, edges=()):
    """A value in [lo_si, hi_si] (SI) as TOML: a plain number in ``unit`` or a string with a unit
    of the same dimension; returns (toml value, expected SI value)."""
    if edges and pk.below(10) == 0:
        e = pk.choice(edges)          # a closed bound, in display units
        return e, e * factor(unit)
    u = pk.uniform()
    si = math.exp(math.log(lo_si) + u * (math.log(hi_si) - math.log(lo_si))) if log else lo_si + u * (hi_si - lo_si)
    form = pk.choice(["plain", "plain", "unit"]) if unit != "1" else "plain"
    if form == "plain":
        x = si / factor(unit)
        if pk.boolean() and abs(x) < 1e15 and float(round(x)) * factor(unit) >= lo_si \
                and float(round(x)) * factor(unit) <= hi_si:
            x = int(round(x))
        return x, x * factor(unit)
    alt = pk.choice(same_dim(unit))
    x = si / factor(alt)
    return f"{x!r} {alt}", x * factor(alt)


TEXT = st.text(st.characters(blacklist_categories=("Cs",), max_codepoint=0xFFFF), max_size=12)
QUARTER_PAIRS = [(a / 4, b / 4) for a in range(5) for b in range(a + 1, 5)]


@st.composite
def valid_scenario(draw):
    """(doc, expected): a valid scenario as a TOML-like dict and {path: SI value} of what it sets."""
    doc, exp = {}, {}
    pk = Pick(draw)

    def put(path, value, si=None):
        set_path(doc, path, value)
        exp[path] = value if si is None else si

    def maybe():
        return pk.below(3) == 0       # each optional field: 1 in 3

    if maybe():
        put("name", draw(TEXT))
    if maybe():
        put("description", draw(TEXT))
    if maybe():
        put("support", pk.choice(SPEC["support"].choices))
    # geometry: aperture, octagon and hub together (they are tied): the octagon's circumradius
    # at most aperture / 1.1, the hub between 0.05 and 0.9 of the octagon's apothem
    if maybe():
        R = math.exp(pk.uniform(math.log(0.1), math.log(3.0)))
        c = R * pk.uniform(0.15, 0.999 / 1.1)
        h = c * math.cos(math.pi / 8) * pk.uniform(0.0501, 0.899)
        for key, si in (("aperture_radius", R), ("center_circumdiameter", 2 * c), ("hub_radius", h)):
            v, s = quantity(pk, "mm", si, si)
            put(f"geometry.{key}", v, s)
    for key, lo, hi in (("focal_length", 0.05, 20.0), ("shaft_length", 0.01, 3.0), ("satellite_edge", 0.01, 1.0)):
        if maybe():
            put(f"geometry.{key}", *quantity(pk, "mm", lo, hi, log=True))
    if maybe():
        pair = pk.choice(QUARTER_PAIRS)
        put("geometry.hinge_fractions", list(pair), pair)
    for key, lo, hi, edges in (("satellite", 0.1, 100.0, ()), ("shaft", 1e-3, 10.0, (0.0,)),
                               ("hinge_bracket", 1e-6, 0.1, ()), ("hub", 1e-3, 1.0, (0.0,))):
        if maybe():
            put(f"mass.{key}", *quantity(pk, "kg", lo, hi, log=True, edges=edges))
    # laminate
    if maybe():
        put("laminate.material", "custom")
        E = {}
        for key in ("E1", "E2", "G12", "G13", "G23"):
            v, E[key] = quantity(pk, "GPa", 1e9, 1e12, log=True)
            put(f"laminate.custom.{key}", v, E[key])
        nu = math.sqrt(E["E1"] / E["E2"]) * pk.uniform(-0.99, 0.99)
        put("laminate.custom.nu12", nu)
        put("laminate.custom.density", *quantity(pk, "kg/m^3", 10.0, 2e4, log=True))
    elif maybe():
        put("laminate.material", "T300/5208")
    if maybe():
        put("laminate.ply_thickness", *quantity(pk, "mm", 1e-5, 1e-3, log=True))
    n_plies = 16
    if maybe():
        n_plies = pk.integer(1, 24)
        put("laminate.n_plies", n_plies)
    if maybe():
        n = pk.choice([1, n_plies])
        vals = [quantity(pk, "deg", -math.pi, math.pi, edges=(-180.0, 180.0)) for _ in range(n)]
        if n == 1 and pk.boolean():
            put("laminate.ply_angles", vals[0][0], (vals[0][1],))
        else:
            put("laminate.ply_angles", [v for v, _ in vals], tuple(s for _, s in vals))
    if maybe():
        put("laminate.center_reference_angle", *quantity(pk, "deg", -math.pi, math.pi, edges=(-180.0, 180.0)))
    if maybe():
        put("laminate.structural_damping", *quantity(pk, "s", 1e-7, 1e-2, log=True, edges=(0.0,)))
    # mesh: always coarse (a build is ~0.1 s)
    put("mesh.center_n", pk.choice((4, 8)))
    put("mesh.petal_n_circ", pk.choice((4, 8)))
    put("mesh.center_n_radial", pk.integer(1, 2))
    put("mesh.petal_n_radial", pk.integer(1, 2))
    for key in ("center_grading", "petal_grading", "hinge_grading"):
        if maybe():
            put(f"mesh.{key}", *quantity(pk, "1", 1.0, 20.0, edges=(1.0, 20.0)))
    if maybe():
        put("mesh.quadrature", pk.integer(3, 8))
    if maybe():
        put("mesh.membrane", pk.choice(SPEC["mesh.membrane"].choices))
    if maybe():
        put("mesh.membrane_stabilization", *quantity(pk, "1", 1e-3, 1.0, edges=(1.0,)))
    # petals and drives
    for name in PETALS:
        if pk.integer(0, 3) == 0:
            p = f"petals.{name}"
            set_path(doc, p, {})
            if maybe():
                put(f"{p}.fold", pk.choice(("forward", "backward")))
            if maybe():
                put(f"{p}.fold_angle", *quantity(pk, "deg", 0.5 * DEG, 179.5 * DEG))
            if pk.boolean():
                put(f"{p}.drive", pk.choice(("elastic", "servo", "hold")))
            if maybe():
                put(f"{p}.start_time", *quantity(pk, "s", 1e-3, 10.0, log=True, edges=(0.0,)))
            if maybe():
                put(f"{p}.method", pk.choice(("ancf-shell", "ancf-plate", "hcm")))
    for key, unit, lo, hi, log, edges in (
            ("stiffness", "N mm/deg", 0.01, 100.0, True, ()),
            ("damping", "N mm s/deg", 1e-3, 100.0, True, (0.0,)),
            ("free_angle_offset", "deg", 0.0, 179.0 * DEG, False, (0.0,)),
            ("release_time", "ms", 0.0, 1.0, False, (0.0, 1000.0))):
        if maybe():
            put(f"elastic.{key}", *quantity(pk, unit, lo, hi, log=log, edges=edges))
    if maybe():
        put("elastic.latch", pk.boolean())
    if maybe():
        put("servo.duration", *quantity(pk, "s", 1e-2, 100.0, log=True))
    if maybe():
        put("servo.rate", *quantity(pk, "deg/s", 0.1 * DEG, 1000 * DEG, log=True))
    law = pk.choice(["cycloidal", "poly345", "poly4567", "constant-rate", "table", None])
    if law is not None:
        put("servo.law", law)
    if law == "table":
        # the first angle must equal the fold angle of every servo petal: give them all the same
        # TOML value (or the default 85 deg when none sets it)
        servo = [n for n in PETALS if draw_drive(doc, n) == "servo"]
        first = next((doc["petals"][n]["fold_angle"] for n in servo if "fold_angle" in doc["petals"][n]), 85.0)
        for n in servo:
            put(f"petals.{n}.fold_angle", first, to_si_like(first, "deg"))
        rows, srows = [[0.0, first]], [(0.0, to_si_like(first, "deg"))]
        t = 0.0
        for _ in range(pk.integer(1, 4)):
            _, ts = quantity(pk, "s", 1e-3, 5.0)
            av, as_ = quantity(pk, "deg", 0.0, math.pi)
            t += ts
            rows.append([f"{t!r} s", av])
            srows.append((t, as_))
        put("servo.table", rows, tuple(srows))
    # simulation and output
    t_end = None
    if maybe():
        t_end, s_t = quantity(pk, "s", 2e-3, 100.0, log=True)
        put("simulation.t_end", t_end, s_t)
    if maybe():
        hi = exp.get("simulation.t_end", 10.0)
        if t_end is not None and pk.integer(0, 9) == 0:
            put("simulation.dt", t_end, exp["simulation.t_end"])   # dt = t_end: allowed
        else:
            put("simulation.dt", *quantity(pk, "s", 1e-6 * hi, 0.999 * hi, log=True))
    if maybe():
        put("simulation.rho_inf", *quantity(pk, "1", 0.0, 1.0, edges=(0.0, 1.0)))
    if maybe():
        put("simulation.step_control", pk.choice(SPEC["simulation.step_control"].choices))
    if maybe():
        put("simulation.tolerance", *quantity(pk, "1", 1e-12, 1e-2, log=True))
    if maybe():
        put("output.every", pk.integer(1, 1000))
    if maybe():
        put("output.vtu_every", pk.integer(0, 100))
    if maybe():
        put("output.plots", pk.boolean())
    if maybe():
        put("hcm.n_modes", pk.integer(0, 20))
    if maybe():
        put("center.method", pk.choice(SPEC["center.method"].choices))
    if maybe():
        put("optics.wavelength", *quantity(pk, "nm", 1e-7, 2e-5, log=True))
    if maybe():
        put("optics.n_zernike", pk.integer(3, 105))
    if maybe():
        put("optics.psf", pk.boolean())
    if maybe():
        put("optics.pupil_samples", pk.integer(32, 512))
    if maybe():
        times = [quantity(pk, "s", 0.0, 10.0, edges=(0.0,)) for _ in range(pk.integer(0, 3))]
        put("optics.map_times", [a for a, _ in times], tuple(b for _, b in times))
    if maybe():
        put("modes.every", *quantity(pk, "s", 1e-3, 10.0, log=True, edges=(0.0,)))
    if maybe():
        put("modes.count", pk.integer(1, 200))
    return doc, exp


def draw_drive(doc, name):
    return doc.get("petals", {}).get(name, {}).get("drive", "hold")


def to_si_like(v, unit):
    """SI value of a TOML quantity as drawn by :func:`quantity` (plain or '<x> <unit>')."""
    if isinstance(v, str):
        num, u = v.split(" ", 1)
        return float(num) * factor(u)
    return v * factor(unit)


# ---- one broken field -----------------------------------------------------------------------
LINE_BREAKS = "\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029"      # what str.splitlines() splits on
KEY_TEXT = st.text(st.characters(blacklist_categories=("Cs", "Cc"), blacklist_characters=LINE_BREAKS,
                                 max_codepoint=0xFFFF), min_size=1, max_size=10)
BARE_KEY = st.from_regex(r"[a-z][a-z0-9_]{0,11}", fullmatch=True)


def leaf_paths(sc):
    out = []
    for p in SPEC:
        if p.startswith("petals."):
            out += [p.replace("<A1..A8>", n) for n in PETALS]
        elif p.startswith("laminate.custom.") and sc.laminate.material != "custom":
            continue
        else:
            out.append(p)
    return out


def concrete(path, draw):
    return path.replace("<A1..A8>", uniform(draw, PETALS))


def uniform(draw, seq):
    """One of ``seq``, each equally likely (``st.sampled_from`` favours the first ones)."""
    return Pick(draw).choice(seq)


def bad_type_value(draw, f):
    if f.kind == "float":
        opts = [True, False, [1.0, 2.0], {"x": 1.0}]
        opts += ["0.5", "1 mm"] if f.unit == "1" else ["wide", "", "1.0.0 mm", "mm 5"]
    elif f.kind == "int":
        opts = [4.0, 2.5, "4", True, [4], {"n": 4}]
    elif f.kind in ("str", "choice"):
        opts = [1, 2.5, True, ["x"], {"x": 1}]
    elif f.kind == "bool":
        opts = ["yes", "true", 1, 0, 1.0, [True]]
    elif f.kind == "pair":
        opts = [0.5, "0.25, 0.75", True, {"a": 0.25}, [True, 0.75], [0.25, "0.75"]]
    elif f.kind == "angles":
        opts = [True, "x", {"a": 1.0}, [True], [[1.0]], ["90"]]
    else:   # the servo table
        opts = [5, "x", True, [1, 2], [[0.0, "x"]], [[0.0, 85.0], {"t": 1}]]
    return uniform(draw, opts)


def out_of_range(draw, f):
    """A bad value of a ranged field, in display units (plain) or as a string (SI unit)."""
    choices = []
    if math.isfinite(f.lo):
        choices.append("lo")
    if math.isfinite(f.hi):
        choices.append("hi")
    if f.kind == "int":
        side = uniform(draw, choices)
        k = draw(st.integers(1, 10 ** 6))
        return int(f.lo) - k if side == "lo" else int(f.hi) + k
    if f.kind != "pair" and draw(st.integers(0, 4)) == 0:
        return uniform(draw, [math.nan, math.inf, -math.inf])
    side = uniform(draw, choices)
    scale = max(1.0, abs(f.hi if side == "hi" else f.lo))
    delta = 0.0 if (f.lo_open if side == "lo" else f.hi_open) and draw(st.booleans()) else \
        scale * uniform(draw, [1e-6, 1e-3, 0.5, 1.0, 10.0, 1e6])
    x = f.lo - delta if side == "lo" else f.hi + delta
    if f.unit not in (None, "1") and draw(st.booleans()):
        alt = uniform(draw, same_dim(f.unit))
        return f"{x * factor(f.unit) / factor(alt)!r} {alt}"
    return x


@st.composite
def broken_scenario(draw, category):
    """(doc, category, field): a file broken in one field, and the dotted path it must name."""
    base, _ = draw(valid_scenario())
    sc = ps.Scenario.from_dict(base)             # the base is valid: its values in SI
    doc = json.loads(json.dumps(base))           # a deep copy
    leaves = leaf_paths(sc)
    if category == "type":
        path = concrete(uniform(draw, leaves), draw)
        set_path(doc, path, bad_type_value(draw, spec(path)))
        return doc, category, path
    if category == "table type":
        tables = ["geometry", "mass", "laminate", "mesh", "center", "petals", "elastic", "servo", "simulation",
                  "output", "hcm", "optics", "modes", "laminate.custom"] + [f"petals.{n}" for n in PETALS]
        path = uniform(draw, tables)
        del_path(doc, path)
        set_path(doc, path, uniform(draw, [5, "x", [1, 2], True, 1.5]))
        return doc, category, path
    if category == "unit":
        dims = [p for p in leaves if spec(p).kind in ("float", "pair", "angles", "table")]
        path = concrete(uniform(draw, dims), draw)
        f = spec(path)
        x = uniform(draw, [1.0, 0.5, 85.0, 2.0])
        if f.kind == "table":
            unit = uniform(draw, f.unit)
            bad = uniform(draw, [f"{x} {uniform(draw, other_dim(unit))}", f"{x} furlong", f"{x}"])
            col = f.unit.index(unit)
            row = [0.0, 85.0]
            row[col] = bad
            set_path(doc, path, [row, [1.0, 0.0]])
            return doc, category, path
        unit = f.unit
        if unit == "1":
            bad = uniform(draw, [f"{x}", f"{x} mm", f"{x} 1"])
        else:
            bad = uniform(draw, [f"{x} {uniform(draw, other_dim(unit))}",
                                        f"{x} furlong", f"{x}", f"{x} {unit}^", f"{x} {unit}/"])
        if f.kind == "pair":
            bad = [bad, 0.75] if draw(st.booleans()) else [0.25, bad]
        elif f.kind == "angles" and draw(st.booleans()):
            bad = [bad] * (sc.laminate.n_plies if draw(st.booleans()) else 1)
        set_path(doc, path, bad)
        return doc, category, path
    if category == "range":
        ranged = [p for p in leaves if spec(p).ranged and spec(p).kind != "table"]
        path = concrete(uniform(draw, ranged), draw)
        f = spec(path)
        bad = out_of_range(draw, f)
        if f.kind == "pair":
            a, b = sc.geometry.hinge_fractions
            bad = [bad, max(b, 0.75)] if bad < 0 else [min(a, 0.25), bad]
        elif f.kind == "angles":
            n = sc.laminate.n_plies
            if n > 1 and draw(st.booleans()):
                vals = [0.0] * n
                vals[draw(st.integers(0, n - 1))] = bad
                bad = vals
        set_path(doc, path, bad)
        return doc, category, path
    if category == "choice":
        path = concrete(uniform(draw, [p for p in leaves if spec(p).kind == "choice"]), draw)
        f = spec(path)
        good = uniform(draw, f.choices)
        bad = uniform(draw, ["", "x", good.upper(), good + " ", good.capitalize(), good[:-1],
                                    good.replace("-", "_"), draw(TEXT)])
        if bad in f.choices:
            bad = good + "?"
        set_path(doc, path, bad)
        return doc, category, path
    if category == "unknown key":
        tables = [t for t in TABLES if t != "petals"] + [f"petals.{n}" for n in PETALS]
        if sc.laminate.material != "custom":
            tables.remove("laminate.custom")
        table = uniform(draw, tables)
        allowed = PETAL_KEYS if table.startswith("petals.") else TABLES[table]
        key = draw(st.one_of(BARE_KEY, KEY_TEXT, st.sampled_from(["E1", "dt", "drive", "t_end", "A1"]),
                             st.sampled_from(allowed).map(lambda k: k.upper())))
        if key in allowed:
            key = key + "_x"
        target = doc
        for k in filter(None, table.split(".")):
            target = target.setdefault(k, {})
        target[key] = uniform(draw, [1, 1.5, "servo", True, [1, 2]])
        return doc, category, f"{table}.{key}" if table else key
    if category == "petal name":
        name = draw(st.one_of(st.sampled_from(["A0", "A9", "a1", "B1", "A10", "A01", "A1 ", " A1", "AA",
                                               "A-1", "A1.5", "petal1", "A\u0661"]),
                              st.from_regex(r"[A-Za-z][0-9]{1,3}", fullmatch=True)))
        if name in PETALS:
            name = name + "0"
        doc.setdefault("petals", {})[name] = uniform(draw, [{"drive": "servo"}, {"fold_angle": 80.0},
                                                                   {}])
        return doc, category, f"petals.{name}"
    if category == "list length":
        what = uniform(draw, ["hinge_fractions", "ply_angles", "table row", "table rows"])
        if what == "hinge_fractions":
            n = uniform(draw, [0, 1, 3, 4])
            set_path(doc, "geometry.hinge_fractions", [0.0, 0.25, 0.5, 0.75][:n] if n < 4 else [0, 0.25, 0.5, 1.0])
            return doc, category, "geometry.hinge_fractions"
        if what == "ply_angles":
            n = sc.laminate.n_plies
            m = draw(st.integers(0, 30).filter(lambda m: m not in (1, n)))
            set_path(doc, "laminate.ply_angles", [45.0 * (i % 3 - 1) for i in range(m)])
            return doc, category, "laminate.ply_angles"
        if what == "table row":
            rows = [[0.0, 85.0], [1.0, 0.0]]
            rows[draw(st.integers(0, 1))] = uniform(draw, [[], [1.0], [1.0, 0.0, 2.0]])
            set_path(doc, "servo.table", rows)
            return doc, category, "servo.table"
        set_path(doc, "servo.law", "table")            # too few rows for the table law
        set_path(doc, "servo.table", uniform(draw, [[], [[0.0, 85.0]]]))
        return doc, category, "servo.table"
    return contradiction(draw, doc, sc, category.removeprefix("contradiction: "))


CATEGORIES = ("type", "table type", "unit", "range", "choice", "unknown key", "petal name", "list length")
CONTRADICTIONS = ("octagon", "aperture", "hub", "petal reach", "small hub", "hinge order", "custom missing", "custom unused",
                  "n_plies", "center_n odd", "petal_n_circ odd", "hinge node", "table start",
                  "table order", "table angle", "fold angle", "dt", "t_end", "nu12")


def contradiction(draw, doc, sc, c):
    g = sc.geometry
    cat = f"contradiction: {c}"
    mm = 1e-3
    if c in ("octagon", "aperture", "hub", "petal reach", "small hub"):
        for key in ("aperture_radius", "center_circumdiameter", "hub_radius"):   # explicit SI values
            set_path(doc, f"geometry.{key}", f"{getattr(g, key)!r} m")
        grow = 1.0 + uniform(draw, [1e-6, 1e-3, 0.1, 1.0, 3.0])
        if c == "octagon":           # circumradius >= aperture radius
            set_path(doc, "geometry.center_circumdiameter", 2 * g.aperture_radius * grow / mm)
            return doc, cat, "geometry.center_circumdiameter"
        if c == "aperture":
            set_path(doc, "geometry.aperture_radius", 0.5 * g.center_circumdiameter / grow / mm)
            return doc, cat, "geometry.aperture_radius"
        if c == "petal reach":       # petals shorter than 10% of the circumradius
            set_path(doc, "geometry.center_circumdiameter", 2 * g.aperture_radius / 1.1 * grow / mm)
            return doc, cat, "geometry.center_circumdiameter"
        if c == "small hub":         # hub below 0.05 x the apothem
            apothem = 0.5 * g.center_circumdiameter * math.cos(math.pi / 8)
            set_path(doc, "geometry.hub_radius", 0.05 * apothem / grow / mm)
            return doc, cat, "geometry.hub_radius"
        bound = 0.9 * 0.5 * g.center_circumdiameter * math.cos(math.pi / 8)
        set_path(doc, "geometry.hub_radius", bound * grow / mm)
        return doc, cat, "geometry.hub_radius"
    if c == "hinge order":
        a = uniform(draw, [0.0, 0.25, 0.5, 0.75, 1.0])
        b = uniform(draw, [x for x in (0.0, 0.25, 0.5, 0.75, 1.0) if x <= a])
        set_path(doc, "geometry.hinge_fractions", [a, b])
        return doc, cat, "geometry.hinge_fractions"
    if c in ("custom missing", "custom unused", "nu12"):
        custom = {"E1": 181, "E2": 10, "G12": 7.17, "G13": 7.17, "G23": 3.78, "nu12": 0.28, "density": 1650}
        if c == "custom missing":
            set_path(doc, "laminate.material", "custom")
            del_path(doc, "laminate.custom")
            return doc, cat, "laminate.material"
        if c == "custom unused":
            if draw(st.booleans()):
                set_path(doc, "laminate.material", "T300/5208")
            else:
                del_path(doc, "laminate.material")
            set_path(doc, "laminate.custom", custom)
            return doc, cat, "laminate.custom"
        if sc.laminate.material != "custom":
            set_path(doc, "laminate.material", "custom")
            set_path(doc, "laminate.custom", custom)
            E1, E2 = 181e9, 10e9            # exact in GPa: the same floats as the library's
        else:
            E1, E2 = sc.laminate.custom.E1, sc.laminate.custom.E2
        nu = math.sqrt(E1 / E2) * (1.0 + uniform(draw, [0.0, 1e-9, 1e-3, 1.0, 10.0]))
        set_path(doc, "laminate.custom.nu12", nu * uniform(draw, [1, -1]))
        return doc, cat, "laminate.custom.nu12"
    if c == "n_plies":               # ply_angles a list of n_plies values, then n_plies changed
        n = sc.laminate.n_plies
        angles = list(sc.laminate.angles) if len(sc.laminate.ply_angles) == n else [sc.laminate.angles[0]] * n
        if n == 1:
            angles = [0.0, 0.0]      # a valid neighbour needs n_plies = 2
            set_path(doc, "laminate.n_plies", 2)
            n = 2
        set_path(doc, "laminate.ply_angles", [f"{a!r} rad" for a in angles])
        set_path(doc, "laminate.n_plies", draw(st.integers(1, 40).filter(lambda m: m != n)))
        return doc, cat, "laminate.n_plies"
    if c in ("center_n odd", "petal_n_circ odd"):
        key = c.split()[0]
        set_path(doc, f"mesh.{key}", draw(st.integers(1, 30)) * 2 + 1)
        return doc, cat, f"mesh.{key}"
    if c == "hinge node":
        fr = g.hinge_fractions
        if any(f in (0.25, 0.75) for f in fr) and draw(st.booleans()):
            key = uniform(draw, ["center_n", "petal_n_circ"])
            set_path(doc, f"mesh.{key}", uniform(draw, [2, 6, 10, 14, 18]))
            return doc, cat, f"mesh.{key}"
        lo, hi = fr[0], fr[1]
        f = lo + (hi - lo) * uniform(draw, [0.1, 0.3, 1 / 3, 0.7, 0.9])
        if abs(8 * f - round(8 * f)) < 1e-6:     # the base meshes have 4 or 8 subdivisions
            f += 1e-3
        set_path(doc, "geometry.hinge_fractions", [f, hi] if draw(st.booleans()) else [lo, f])
        return doc, cat, "geometry.hinge_fractions"
    if c in ("table start", "table order", "table angle", "fold angle"):
        # a valid neighbour with the table law: every servo petal at the table's first angle
        servo = [n for n, p in sc.petals.items() if p.drive == "servo"]
        if not servo or c == "fold angle":
            k = uniform(draw, PETALS)
            servo = sorted(set(servo) | {k})
            set_path(doc, f"petals.{k}.drive", "servo")
        first = sc.petals[servo[0]].fold_angle
        for n in servo:
            set_path(doc, f"petals.{n}.fold_angle", f"{first!r} rad")
        rows = [[0.0, f"{first!r} rad"], [1.0, 40.0], [2.5, 0.0]]
        set_path(doc, "servo.law", "table")
        if c == "table start":
            rows[0][0] = uniform(draw, [1e-3, 0.5, -1.0, "1 ms"])
            rows[1][0], rows[2][0] = 10.0, 20.0
        elif c == "table order":
            i = draw(st.integers(1, 2))
            rows[i][0] = rows[i - 1][0] - uniform(draw, [0.0, 1e-3, 0.5])
        elif c == "table angle":
            rows[0][1] = f"{first + uniform(draw, [1e-6, 0.1, -0.1]):.17g} rad"
        set_path(doc, "servo.table", rows)
        if c == "fold angle":
            k = uniform(draw, servo)
            set_path(doc, f"petals.{k}.fold_angle", f"{first * uniform(draw, [0.5, 0.9, 0.99]):.17g} rad")
            return doc, cat, f"petals.{k}.fold_angle"
        return doc, cat, "servo.table"
    s = sc.simulation
    for key in ("t_end", "dt"):
        set_path(doc, f"simulation.{key}", f"{getattr(s, key)!r} s")
    grow = 1.0 + uniform(draw, [1e-6, 1e-3, 1.0, 100.0])
    if c == "dt":
        set_path(doc, "simulation.dt", f"{s.t_end * grow!r} s")
        return doc, cat, "simulation.dt"
    set_path(doc, "simulation.t_end", f"{s.dt / grow!r} s")
    return doc, cat, "simulation.t_end"


# ---- the checks ------------------------------------------------------------------------------
BUILD_EVERY = 5
N_VALID, N_BROKEN, N_CONTRADICTING = 520, 150, 20   # per category / kind
FUZZ = settings(deadline=None, derandomize=True, database=None, print_blob=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much, HealthCheck.large_base_example])


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def _cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["run", *map(str, argv)])
    return rc, out.getvalue(), err.getvalue()


def _case_dir(workdir, kind, counts):
    """The test's folder, emptied (one folder for all its cases: cheaper than one each)."""
    counts[kind] += 1
    d = workdir / kind
    d.mkdir(exist_ok=True)
    for p in d.iterdir():
        shutil.rmtree(p) if p.is_dir() else p.unlink()
    return d


def names(line, path):
    return re.search(rf"(?<![\w.]){re.escape(path)}(?![\w])", line) is not None


def check_model(sc):
    """Build the multibody model (no time step) and check its folded start."""
    from petalsim.fdst.model import build_model
    model = build_model(sc)
    problem = model.system.compile()
    assert len(model.petals) == 8 and len(model.joints) == 8
    assert list(model.fold_angles) == [sc.petals[n].fold_angle for n in PETALS]
    assert list(model.forward) == [sc.petals[n].fold == "forward" for n in PETALS]
    assert (model.spacecraft is None) == (sc.support == "center-fixed")
    violation = problem.constraint_violation(problem.constraint_residual(0.0, problem.q0))
    assert violation <= 1e-9, violation          # reference 0: the folded start is consistent


def cases_run(given_test, **kwargs) -> collections.Counter:
    """Run every drawn case of a Hypothesis test and return what its cases counted (each test
    counts its own cases, so that no test depends on which others ran before it)."""
    counts = collections.Counter()
    given_test(counts=counts, **kwargs)
    return counts


@settings(FUZZ, max_examples=N_VALID)
@given(case=valid_scenario())
def valid_file_loads_saves_and_builds(case, workdir, counts):
    doc, expected = case
    d = _case_dir(workdir, "valid", counts)
    path = d / "scenario.toml"
    path.write_text(dumps(doc), encoding="utf-8")
    sc = ps.load_scenario(path)
    for p, want in expected.items():
        got = get(sc, p)
        if isinstance(want, float):
            assert got == pytest.approx(want, rel=1e-12, abs=1e-300), p
        elif isinstance(want, tuple) and want and isinstance(want[0], tuple):
            for row_got, row_want in zip(got, want, strict=True):
                assert row_got == pytest.approx(row_want, rel=1e-12, abs=1e-300), p
        elif isinstance(want, tuple):
            assert got == pytest.approx(want, rel=1e-12, abs=1e-300), p
        else:
            assert got == want, p
    saved = d / "saved.toml"
    rc, out, err = _cli(path, "--save-scenario", saved)
    assert rc == 0 and err == "", err
    assert out.startswith(f"petalsim: wrote {saved}")
    assert ps.load_scenario(saved) == sc
    if counts["valid"] % BUILD_EVERY == 1:
        check_model(sc)
        counts["built"] += 1


def test_valid_files_load_save_and_build(workdir):
    counts = cases_run(valid_file_loads_saves_and_builds, workdir=workdir)
    assert counts["valid"] >= N_VALID and counts["built"] >= N_VALID // BUILD_EVERY, dict(counts)


@settings(FUZZ, max_examples=N_BROKEN)
@given(data=st.data())
def broken_file_is_refused(category, data, workdir, counts):
    check_broken(data.draw(broken_scenario(category)), workdir, counts)


@pytest.mark.parametrize("category", CATEGORIES)
def test_broken_files_exit_2_with_one_line_naming_the_field(category, workdir):
    counts = cases_run(broken_file_is_refused, category=category, workdir=workdir)
    assert counts[f"broken: {category}"] >= N_BROKEN, dict(counts)


@settings(FUZZ, max_examples=N_CONTRADICTING)
@given(data=st.data())
def contradicting_file_is_refused(kind, data, workdir, counts):
    check_broken(data.draw(broken_scenario(f"contradiction: {kind}")), workdir, counts)


@pytest.mark.parametrize("kind", CONTRADICTIONS)
def test_contradicting_fields_exit_2_with_one_line_naming_the_field(kind, workdir):
    counts = cases_run(contradicting_file_is_refused, kind=kind, workdir=workdir)
    assert counts[f"broken: contradiction: {kind}"] >= N_CONTRADICTING, dict(counts)


def check_broken(case, workdir, counts):
    doc, category, field = case
    d = _case_dir(workdir, "broken", counts)
    counts[f"broken: {category}"] += 1
    path = d / "scenario.toml"
    text = dumps(doc)
    path.write_text(text, encoding="utf-8")
    rc, out, err = _cli(path, "--out", d / "out", "--save-scenario", d / "saved.toml")
    assert rc == 2, (text, out, err)
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and err.endswith("\n"), (text, err)
    assert lines[0].startswith("petalsim: error: ")
    shown_field = " ".join(field.split("\n"))
    assert names(lines[0], shown_field), (field, lines[0], text)
    assert sorted(p.name for p in d.iterdir()) == ["scenario.toml"]     # nothing written
    with pytest.raises(ps.InputError) as info:
        ps.load_scenario(path)
    assert lines[0] == "petalsim: error: " + " ".join(str(info.value).split("\n"))


def test_field_table_is_the_schema(capsys):
    """The table above against `petalsim schema` (every key) and against Scenario() (every
    default, SI, rel. 1e-12: this checks the unit factors used as the reference)."""
    assert main(["schema"]) == 0
    listed = {ln.split()[0] for ln in capsys.readouterr().out.splitlines() if re.match(r"^\S+\s+= ", ln)}
    assert listed == set(SPEC)
    default = ps.Scenario()
    for p, f in SPEC.items():
        if f.default is None:
            continue
        got = get(default, p.replace("<A1..A8>", "A1"))
        if f.kind in ("float", "pair", "angles"):
            want = [x * factor(f.unit) for x in (f.default if f.kind != "float" else [f.default])]
            assert list(got if f.kind != "float" else [got]) == pytest.approx(want, rel=1e-12, abs=1e-300), p
        else:
            assert got == f.default, p
    for t, keys in TABLES.items():                        # every table's keys, in order
        obj = default if not t else get(default, t)
        if t == "laminate.custom":
            obj = ps.Scenario.from_dict({"laminate": {"material": "custom", "custom": {
                "E1": 1, "E2": 1, "G12": 1, "G13": 1, "G23": 1, "nu12": 0, "density": 1}}}).laminate.custom
        assert [f.name for f in dataclasses.fields(obj)] == keys, t


# ---- cases the fuzzing found (each was a bug; fixed) -------------------------------------------
def test_bug_name_outside_the_bmp_round_trips(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('name = "petal \U0001F680"\n', encoding="utf-8")
    sc = ps.load_scenario(path)
    assert sc.name == "petal \U0001F680"
    rc, _, err = _cli(path, "--save-scenario", tmp_path / "saved.toml")
    assert rc == 0 and err == ""
    assert ps.load_scenario(tmp_path / "saved.toml") == sc


@pytest.mark.parametrize("geometry", ["hub_radius = 0.01", "center_circumdiameter = 999.9"])
def test_bug_validated_geometry_that_cannot_be_meshed(tmp_path, geometry):
    """Refused at validation: exit 2, one line naming the field, nothing written."""
    path = tmp_path / "s.toml"
    path.write_text(f"[geometry]\n{geometry}\n[simulation]\nt_end = 0.002\n[output]\nvtu_every = 0\n"
                    "plots = false\n")
    out = tmp_path / "out"
    rc, stdout, err = _cli(path, "--out", out)
    assert rc == 2 and stdout == "", err
    assert len(err.splitlines()) == 1 and names(err, "geometry." + geometry.split()[0]), err
    assert not out.exists()
    with pytest.raises(ps.InputError, match=r"^geometry\." + geometry.split()[0]):
        ps.load_scenario(path)


@pytest.mark.parametrize("key", ["a\\rb", "a\\u2028b", "a\\u000bb"])
def test_bug_unknown_key_with_a_line_break_is_one_line(tmp_path, key):
    path = tmp_path / "s.toml"
    path.write_text(f'"{key}" = 1\n')
    rc, out, err = _cli(path, "--out", tmp_path / "out")
    assert rc == 2 and out == ""
    assert len(err.splitlines()) == 1


def test_case_count():
    """At least 2000 files in all, >= 100 models built, every kind of break drawn: the minimum
    each fuzz test asserts of its own cases."""
    assert len(CATEGORIES) == 8 and len(CONTRADICTIONS) == 19
    assert N_VALID + len(CATEGORIES) * N_BROKEN + len(CONTRADICTIONS) * N_CONTRADICTING >= 2000
    assert N_VALID // BUILD_EVERY >= 100
