"""Scenario files: the one schema of every F-DST run parameter, its TOML form and its validation.

Workflow::

    from petalsim.scenario import load_scenario, Scenario
    sc = load_scenario("my_run.toml")            # or Scenario.from_dict({...}), or a preset
    sc.geometry.aperture_radius                  # 0.5   (SI inside: m, kg, s, rad, Pa, N m/rad)
    sc.deploying                                 # ('A1',)
    open("copy.toml", "w").write(sc.to_toml())   # reads back to an equal Scenario

The dataclasses below are the single source of each parameter's name, type, default, display
unit, constraint and doc string: parsing, validation, :meth:`Scenario.to_toml` and the
``petalsim schema`` listing are all generated from them.

In a TOML file a quantity is either a plain number, in the field's display unit (stated by
``petalsim schema``: mm, deg, s, N mm/deg, ...), or a string with its own unit (``"0.5 m"``,
``"85 deg"``, ``"1.48 rad"``); the conversion to SI happens in :func:`petalsim.units.to_si`.
Every error is an :class:`~petalsim.errors.InputError` with one line naming the full field path,
the bad value and what is allowed. Unknown keys are errors.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
import typing
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path

from . import materials, units
from .errors import InputError
from .io import toml_writer

__all__ = ["Scenario", "Geometry", "Mass", "Ply", "LaminateSpec", "MeshSpec", "Petal", "Petals",
           "ElasticHinge", "Servo", "Simulation", "Output", "PETALS", "load_scenario",
           "schema_fields", "format_schema", "servo_motion"]

PETALS = tuple(f"A{k + 1}" for k in range(8))
MATERIALS = {"T300/5208": materials.T300_5208}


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


def param(default=MISSING, *, doc: str, unit=None, check=None, factory=MISSING):
    return field(default=default, default_factory=factory,
                 metadata={"param": Param(doc=doc, unit=unit, check=check)})


def _q(value, unit):
    """A default written in display units, stored in SI."""
    return units.to_si(value, unit)


# ---- the schema ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Geometry:
    """Deployed geometry of the mirror (paraboloid z = r^2 / (4 f), optical axis +z)."""
    aperture_radius: float = param(_q(500, "mm"), unit="mm", check=POSITIVE,
                                   doc="rim radius of the deployed primary mirror")
    focal_length: float = param(_q(1000, "mm"), unit="mm", check=POSITIVE,
                                doc="focal length f of the paraboloid z = r^2/(4 f) (assumed: the paper's value was lost)")
    center_circumdiameter: float = param(_q(350, "mm"), unit="mm", check=POSITIVE,
                                         doc="circumcircle diameter of the regular-octagon center mirror C")
    hinge_fractions: tuple[float, float] = param((0.25, 0.75), unit="1", check=Range(0.0, 1.0),
                                                 doc="positions of a petal's two hinge points along its octagon edge (fractions of the edge length; times mesh.petal_n_circ must be whole numbers)")
    shaft_length: float = param(_q(400, "mm"), unit="mm", check=POSITIVE,
                                doc="length of the rigid shaft from the mirror vertex to the satellite, along the optical axis")
    satellite_edge: float = param(_q(100, "mm"), unit="mm", check=POSITIVE,
                                  doc="edge of the satellite body (a rigid uniform cube)")
    hub_radius: float = param(_q(30, "mm"), unit="mm", check=POSITIVE,
                              doc="plan-view radius of the rigid hub (the shaft's flange) bonded to the back of the center mirror: every shell point within it moves rigidly with the shaft (assumed)")

    def _check(self, path):
        if not 0.5 * self.center_circumdiameter < self.aperture_radius:
            raise InputError(f"{path}.center_circumdiameter: must be < 2 x {path}.aperture_radius = "
                             f"{_show(2 * self.aperture_radius, 'mm')} (the center mirror must lie inside "
                             f"the aperture), got {_show(self.center_circumdiameter, 'mm')}")
        apothem = 0.5 * self.center_circumdiameter * math.cos(math.pi / 8)
        if not self.hub_radius < 0.9 * apothem:
            raise InputError(f"{path}.hub_radius: must be < 0.9 x the center octagon's apothem = "
                             f"{_show(0.9 * apothem, 'mm')}, got {_show(self.hub_radius, 'mm')}")
        a, b = self.hinge_fractions
        if not a < b:
            raise InputError(f"{path}.hinge_fractions: must be increasing, got [{a:g}, {b:g}]")


@dataclass(frozen=True)
class Mass:
    """Masses of the rigid parts (the mirror's mass follows from the laminate)."""
    satellite: float = param(1.33, unit="kg", check=POSITIVE,
                             doc="mass of the satellite body, uniform cube (assumed: a 1U CubeSat)")
    shaft: float = param(0.05, unit="kg", check=NON_NEGATIVE, doc="mass of the connecting shaft (assumed)")
    hinge_bracket: float = param(2e-4, unit="kg", check=POSITIVE,
                                 doc="mass of each rigid hinge bracket (two per petal, bonded along the hinge "
                                     "edge between the hinge points of the petal and of the center mirror); the "
                                     "paper's hinges are massless, so small by default (assumed)")
    hub: float = param(0.0, unit="kg", check=NON_NEGATIVE,
                       doc="mass of the hub flange, a uniform disk of geometry.hub_radius at the mirror vertex (assumed: massless, like the paper's mount; the shell inside the hub is counted with the mirror)")


@dataclass(frozen=True)
class Ply:
    """A custom unidirectional ply (used when laminate.material = "custom")."""
    E1: float = param(unit="GPa", check=POSITIVE, doc="Young's modulus along the fibre")
    E2: float = param(unit="GPa", check=POSITIVE, doc="Young's modulus across the fibre")
    G12: float = param(unit="GPa", check=POSITIVE, doc="in-plane shear modulus")
    G13: float = param(unit="GPa", check=POSITIVE, doc="transverse shear modulus 1-3")
    G23: float = param(unit="GPa", check=POSITIVE, doc="transverse shear modulus 2-3")
    nu12: float = param(unit="1", doc="major Poisson ratio, |nu12| < sqrt(E1/E2)")
    density: float = param(unit="kg/m^3", check=POSITIVE, doc="mass density")

    def _check(self, path):
        self.to_material()  # raises with a "ply." prefix; rewritten by the caller
        return None

    def to_material(self, name: str = "custom") -> materials.OrthotropicPly:
        return materials.OrthotropicPly(E1=self.E1, E2=self.E2, G12=self.G12, G13=self.G13,
                                        G23=self.G23, nu12=self.nu12, density=self.density, name=name)


@dataclass(frozen=True)
class LaminateSpec:
    """The mirror laminate: every sub-mirror is the same ply stack."""
    material: str = param("T300/5208", check=Choice(tuple(MATERIALS) + ("custom",)),
                          doc='ply material: a preset name, or "custom" with a [laminate.custom] table')
    custom: Ply | None = param(None, doc='the ply constants when material = "custom"')
    ply_thickness: float = param(_q(0.125, "mm"), unit="mm", check=POSITIVE, doc="thickness of one ply")
    n_plies: int = param(16, check=Range(1.0), doc="number of plies")
    ply_angles: tuple[float, ...] = param((_q(90, "deg"),), unit="deg", check=Range(-180.0, 180.0),
                                          doc="fibre angle of each ply (one value for all, or a list of n_plies), bottom to top; on a petal from its meridian (radial) direction, on the center mirror from the reference direction below")
    center_reference_angle: float = param(0.0, unit="deg", check=Range(-180.0, 180.0),
                                          doc="ply reference direction on the center octagon, angle from the x axis about z (assumed: the x axis)")
    structural_damping: float = param(1e-4, unit="s", check=NON_NEGATIVE,
                                      doc="Kelvin-Voigt structural damping beta of the shells: resultants beta ABD (strain rates); for small vibrations stiffness proportional, modal damping ratio beta omega / 2")

    def _check(self, path):
        if self.material == "custom" and self.custom is None:
            raise InputError(f"{path}.custom: required when {path}.material = 'custom' "
                             "(a table with E1, E2, G12, G13, G23, nu12, density)")
        if self.material != "custom" and self.custom is not None:
            raise InputError(f"{path}.custom: given but {path}.material = {self.material!r}; "
                             "set material = 'custom' to use it")
        if len(self.ply_angles) not in (1, self.n_plies):
            raise InputError(f"{path}.ply_angles: must be one value or a list of {path}.n_plies = "
                             f"{self.n_plies} values, got {len(self.ply_angles)} values")

    @property
    def angles(self) -> tuple[float, ...]:
        """Fibre angle of every ply, bottom to top [rad] (``n_plies`` values)."""
        return self.ply_angles * self.n_plies if len(self.ply_angles) == 1 else self.ply_angles

    @property
    def thickness(self) -> float:
        """Total laminate thickness [m]."""
        return self.n_plies * self.ply_thickness

    def ply_material(self) -> materials.OrthotropicPly:
        """The ply material (SI) as a :class:`petalsim.materials.OrthotropicPly`."""
        return self.custom.to_material() if self.material == "custom" else MATERIALS[self.material]


@dataclass(frozen=True)
class MeshSpec:
    """Shell mesh density per sub-mirror and shell options."""
    center_n: int = param(4, check=Range(2.0), doc="center mirror: subdivisions per octagon edge (an O-grid of 8 x center_n radial lines from the hub circle to the octagon); even")
    center_n_radial: int = param(6, check=Range(1.0), doc="center mirror: subdivisions from the hub circle to the octagon edge")
    center_ratio: float = param(1.3, unit="1", check=Range(1.0, 4.0),
                                doc="center mirror: growth ratio of consecutive radial steps from the hub outward (1 = equal steps)")
    petal_n_radial: int = param(6, check=Range(1.0), doc="petal subdivisions from hinge edge to rim")
    petal_n_circ: int = param(8, check=Range(2.0), doc="petal subdivisions along the hinge edge; even")
    petal_ratio: float = param(1.3, unit="1", check=Range(1.0, 4.0),
                               doc="petal: growth ratio of consecutive radial steps from the hinge edge to the rim (1 = equal steps)")
    quadrature: int = param(4, check=Range(2.0, 8.0), doc="shell quadrature: n x n Gauss points per element")
    membrane: str = param("assumed", check=Choice(("assumed", "compatible")),
                          doc="shell membrane strains: assumed (a linear field per element plus a stabilizing share of the compatible strain: free of membrane locking) or compatible (pointwise; locks on coarse curved meshes)")
    membrane_stabilization: float = param(0.1, unit="1", check=Range(0.0, 1.0, lo_open=True),
                                          doc="share of the compatible membrane strain kept by the assumed membrane (scales the stiffness of the would-be in-plane mechanisms by its square)")

    def _check(self, path):
        if self.center_n % 2:
            raise InputError(f"{path}.center_n: must be even (so that the hinge joint JQ0, the edge "
                             f"midpoint, is a node), got {self.center_n}")
        if self.petal_n_circ % 2:
            raise InputError(f"{path}.petal_n_circ: must be even (so that the rim midpoint Q0 is a "
                             f"node), got {self.petal_n_circ}")


@dataclass(frozen=True)
class Petal:
    """One surrounding sub-mirror: its folding and its drive."""
    fold: str = param("forward", check=Choice(("forward", "backward")),
                      doc="fold direction: forward = toward the focus; default forward for A1, A3, A5, A7 (crosswise folding)")
    fold_angle: float = param(_q(85, "deg"), unit="deg", check=Range(0.0, 180.0, lo_open=True, hi_open=True),
                              doc="fold angle at the start (the folded petal is the deployed one rotated about its hinge axis)")
    drive: str = param("hold", check=Choice(("elastic", "servo", "hold")),
                       doc="elastic = spring-damper hinge ([elastic]); servo = prescribed angle ([servo]); hold = held at the fold angle")
    start_time: float = param(0.0, unit="s", check=NON_NEGATIVE, doc="time the drive starts (held folded before)")


def _petal(fold):
    return lambda: Petal(fold=fold)


@dataclass(frozen=True)
class Petals:
    """The eight petals A1..A8 (A_k hinged to octagon edge k-1, centred on 45 (k-1) deg)."""
    A1: Petal = param(doc="petal A1 (on +x)", factory=_petal("forward"))
    A2: Petal = param(doc="petal A2", factory=_petal("backward"))
    A3: Petal = param(doc="petal A3 (on +y)", factory=_petal("forward"))
    A4: Petal = param(doc="petal A4", factory=_petal("backward"))
    A5: Petal = param(doc="petal A5 (on -x)", factory=_petal("forward"))
    A6: Petal = param(doc="petal A6", factory=_petal("backward"))
    A7: Petal = param(doc="petal A7 (on -y)", factory=_petal("forward"))
    A8: Petal = param(doc="petal A8", factory=_petal("backward"))

    _unknown = "no such petal; the petals are A1..A8"

    def __getitem__(self, name: str) -> Petal:
        if name not in PETALS:
            raise KeyError(name)
        return getattr(self, name)

    def items(self):
        return tuple((n, getattr(self, n)) for n in PETALS)


@dataclass(frozen=True)
class ElasticHinge:
    """Elastic hinge (coil spring + damper), for every petal with drive = "elastic".

    Torque in the deploying sense ``M = K (theta + offset) + c dtheta/dt`` with ``theta`` the hinge
    angle still to go (it decreases while deploying, so the damping opposes the motion); this is
    the paper's ``M = K (theta_deployed - phi) - c dphi/dt`` in the opening angle
    ``phi = fold_angle - theta``. The spring is free at ``theta = -offset``.
    """
    stiffness: float = param(_q(30, "N mm/deg"), unit="N mm/deg", check=POSITIVE, doc="spring stiffness K")
    damping: float = param(_q(25, "N mm s/deg"), unit="N mm s/deg", check=NON_NEGATIVE, doc="damping c")
    free_angle_offset: float = param(0.0, unit="deg", check=Range(0.0, 180.0, hi_open=True),
                                     doc="spring free angle beyond the deployed angle (preload)")
    latch: bool = param(True, doc="lock the hinge when it reaches the deployed angle")
    release_time: float = param(_q(5, "ms"), unit="ms", check=Range(0.0, 1000.0),
                                doc="time over which the release mechanism lets the spring's torque rise smoothly from 0 to full at the petal's start (0 = at once; a sudden release excites the shell's highest modes at the hinge bracket, see petalsim.mbs.forces.release_ramp)")


@dataclass(frozen=True)
class Servo:
    """Servo motor (prescribed hinge angle), for every petal with drive = "servo".

    Angles are the hinge angle still to go and times count from the petal's start time. Laws:
    cycloidal ``theta(t) = theta0 (1 - t/T + sin(2 pi t/T)/(2 pi))``; constant-rate
    ``theta = max(theta0 - rate t, 0)``; table: monotone cubic (PCHIP) through the points.
    """
    law: str = param("cycloidal", check=Choice(("cycloidal", "constant-rate", "table")),
                     doc="hinge-angle law")
    duration: float = param(85.0 / 15.0, unit="s", check=POSITIVE,
                            doc="cycloidal law: time T to deploy (zero rate at both ends; default 85/15 s)")
    rate: float = param(_q(15, "deg/s"), unit="deg/s", check=POSITIVE, doc="constant-rate law: hinge rate")
    table: tuple[tuple[float, float], ...] = param((), unit=("s", "deg"),
                                                   doc="table law: [time, hinge angle] rows, times strictly increasing from 0, the first angle equal to the petal's fold angle")

    def _check(self, path):
        if self.law != "table":
            return
        if len(self.table) < 2:
            raise InputError(f"{path}.table: required when {path}.law = 'table': at least 2 rows "
                             f"[time s, angle deg], got {len(self.table)}")
        times = [r[0] for r in self.table]
        if times[0] != 0.0:
            raise InputError(f"{path}.table: the first time must be 0 s, got {_show(times[0], 's')}")
        for i in range(1, len(times)):
            if not times[i] > times[i - 1]:
                raise InputError(f"{path}.table[{i}]: times must be strictly increasing, got "
                                 f"{_show(times[i], 's')} after {_show(times[i - 1], 's')}")


@dataclass(frozen=True)
class Simulation:
    """Time integration (generalized-alpha)."""
    t_end: float = param(10.0, unit="s", check=POSITIVE, doc="end time of the simulation")
    dt: float = param(1e-3, unit="s", check=POSITIVE, doc="time step")
    rho_inf: float = param(0.9, unit="1", check=Range(0.0, 1.0),
                           doc="generalized-alpha spectral radius at infinite frequency (1 = no numerical damping)")

    def _check(self, path):
        if self.dt > self.t_end:
            raise InputError(f"{path}.dt: must be <= {path}.t_end = {_show(self.t_end, 's')}, "
                             f"got {_show(self.dt, 's')}")


@dataclass(frozen=True)
class Output:
    """What is written, and how often."""
    every: int = param(10, check=Range(1.0), doc="write results.nc every this many time steps")
    vtu_every: int = param(5, check=Range(0.0), doc="write a VTU frame of the mirror every this many outputs (0: none)")
    plots: bool = param(True, doc="write PNG plots at the end of the run")


@dataclass(frozen=True)
class Scenario:
    """One F-DST run: telescope, laminate, mesh, support, petals and drives, time integration."""
    name: str = param("scenario", doc="label of the run (written into results.nc)")
    description: str = param("", doc="one line saying what the run is")
    support: str = param("center-fixed", check=Choice(("center-fixed", "free-floating")),
                         doc="center-fixed: the center mirror's hub is clamped; free-floating: nothing is fixed, no external force (the hub is part of the spacecraft body)")
    geometry: Geometry = param(doc="mirror, shaft and satellite geometry", factory=Geometry)
    mass: Mass = param(doc="rigid-part masses", factory=Mass)
    laminate: LaminateSpec = param(doc="mirror laminate", factory=LaminateSpec)
    mesh: MeshSpec = param(doc="shell meshes", factory=MeshSpec)
    petals: Petals = param(doc="the eight petals", factory=Petals)
    elastic: ElasticHinge = param(doc="elastic hinge parameters", factory=ElasticHinge)
    servo: Servo = param(doc="servo law parameters", factory=Servo)
    simulation: Simulation = param(doc="time integration", factory=Simulation)
    output: Output = param(doc="output cadence", factory=Output)

    def __post_init__(self):
        _validate(self, "")

    def _check(self, path):
        for f in self.geometry.hinge_fractions:
            for key in ("center_n", "petal_n_circ"):
                j = f * getattr(self.mesh, key)
                if abs(j - round(j)) > 1e-9:
                    raise InputError(f"geometry.hinge_fractions: {f:g} x mesh.{key} = {j:g} must be a "
                                     f"whole number (a hinge point must be a node of both meshes); e.g. "
                                     f"mesh.{key} a multiple of 4")
        if self.servo.law == "table":
            first = self.servo.table[0][1]
            for name, p in self.petals.items():
                if p.drive == "servo" and abs(first - p.fold_angle) > 1e-9:
                    raise InputError(f"servo.table: the first angle ({_show(first, 'deg')}) must equal the "
                                     f"fold angle of petal {name} (petals.{name}.fold_angle = "
                                     f"{_show(p.fold_angle, 'deg')})")

    # ---- views
    @property
    def deploying(self) -> tuple[str, ...]:
        """Names of the petals whose drive is not "hold"."""
        return tuple(n for n, p in self.petals.items() if p.drive != "hold")

    def summary(self) -> str:
        """One line: what deploys, how, on what support, for how long."""
        drives = sorted({self.petals[n].drive for n in self.deploying})
        dep = "+".join(self.deploying) or "no petal"
        return (f"{dep} by {'/'.join(drives) or 'nothing'}, {self.support}, "
                f"t_end {self.simulation.t_end:g} s, dt {self.simulation.dt * 1e3:g} ms")

    # ---- conversions
    @classmethod
    def from_dict(cls, data: dict) -> "Scenario":
        """Parse and validate a TOML-like dict (display units or unit strings)."""
        return _parse(cls, data, "", None)

    @classmethod
    def from_toml(cls, text: str, source: str = "<string>") -> "Scenario":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"{source}: invalid TOML: {exc}") from None
        return cls.from_dict(data)

    def to_dict(self) -> dict:
        """The TOML form: display units, every field explicit."""
        return _to_dict(self)

    def to_toml(self) -> str:
        """TOML text that :func:`load_scenario` reads back to an equal Scenario."""
        comments = {}
        for f in schema_fields(collapse=False):
            comments[f.path] = f.unit if f.unit else None
        header = (f"petalsim scenario: {self.summary()}\n"
                  "A plain number is in the unit in the comment after it; a string may carry its "
                  "own unit (\"0.5 m\").\nEvery key: petalsim schema")
        return toml_writer.dumps(self.to_dict(), comments, header)

    def save(self, path) -> Path:
        path = Path(path)
        path.write_text(self.to_toml())
        return path

    def updated(self, overrides: dict) -> "Scenario":
        """A new, validated Scenario with ``overrides`` (a nested TOML-like dict) merged in."""
        return Scenario.from_dict(_merge(self.to_dict(), overrides))


def load_scenario(path) -> Scenario:
    """Read and validate a scenario TOML file. Raises InputError (one line) on any problem."""
    p = Path(path)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise InputError(f"{path}: no such scenario file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read: {exc}") from None
    return Scenario.from_toml(text, source=str(path))


def servo_motion(servo: Servo, fold_angle: float, t: float) -> tuple[float, float, float]:
    """Prescribed hinge angle still to go, its rate and acceleration at time ``t`` [s] after the
    drive starts: ``(theta [rad], dtheta/dt [rad/s], d2theta/dt2 [rad/s^2])``."""
    th0 = fold_angle
    if t <= 0.0:
        return th0, 0.0, 0.0
    if servo.law == "cycloidal":
        T = servo.duration
        if t >= T:
            return 0.0, 0.0, 0.0
        s = 2.0 * math.pi * t / T
        return (th0 * (1.0 - t / T + math.sin(s) / (2.0 * math.pi)),
                -th0 / T * (1.0 - math.cos(s)), -th0 / T ** 2 * 2.0 * math.pi * math.sin(s))
    if servo.law == "constant-rate":
        if t >= th0 / servo.rate:
            return 0.0, 0.0, 0.0
        return th0 - servo.rate * t, -servo.rate, 0.0
    from scipy.interpolate import PchipInterpolator
    tt, aa = zip(*servo.table)
    if t >= tt[-1]:
        return aa[-1], 0.0, 0.0
    p = PchipInterpolator(tt, aa)
    return float(p(t)), float(p(t, 1)), float(p(t, 2))


# ---- machinery -----------------------------------------------------------------------------
def _join(path, name):
    return f"{path}.{name}" if path else name


def _show(si, unit) -> str:
    try:
        v = units.from_si(si, unit)
    except ValueError:
        v = si / units.parse_unit(unit)[0]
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
        if not items:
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
                shown = repr(x) if isinstance(x, str) else (_show(x, unit) if unit else f"{x!r}")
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


def schema_fields(cls=Scenario, path="", default_obj=None, *, collapse=True) -> list[SchemaField]:
    """Every leaf field of the schema: path, type, default, display unit, constraint and doc.

    With ``collapse``, the eight petals are listed once as ``petals.<A1..A8>.<field>``.
    """
    out, hints = [], _hints(cls)
    for f in fields(cls):
        meta, t, p = f.metadata["param"], hints[f.name], _join(path, f.name)
        dflt = (getattr(default_obj, f.name) if default_obj is not None else
                f.default if f.default is not MISSING else
                f.default_factory() if f.default_factory is not MISSING else MISSING)
        sub = _optional_of(t) or (t if _is_dataclass_type(t) else None)
        if sub is not None:
            if collapse and sub is Petals:
                out += _collapsed_petals(p, dflt)
                continue
            out += schema_fields(sub, p, dflt if dataclasses.is_dataclass(dflt) else None, collapse=collapse)
            continue
        unit = meta.unit if isinstance(meta.unit, str) else ("[" + ", ".join(meta.unit) + "]" if meta.unit else "")
        out.append(SchemaField(p, _type_name(t, meta), _fmt_default(dflt, t, meta),
                               "" if unit == "1" else unit,
                               meta.check.text(None if unit == "1" else unit) if meta.check else "", meta.doc))
    return out


def _collapsed_petals(path, petals):
    rows = []
    per = {n: schema_fields(Petal, "", petals[n], collapse=False) for n in PETALS}
    for i, base in enumerate(per["A1"]):
        groups: dict[str, list[str]] = {}
        for n in PETALS:
            groups.setdefault(per[n][i].default, []).append(n)
        default = base.default if len(groups) == 1 else "; ".join(
            f"{d} ({', '.join(ns)})" for d, ns in groups.items())
        rows.append(dataclasses.replace(base, path=f"{path}.<A1..A8>.{base.path}", default=default))
    return rows


def format_schema(markdown: bool = False) -> str:
    """The ``petalsim schema`` listing (plain text, or a Markdown table)."""
    rows = schema_fields()
    head = ("petalsim scenario schema (TOML). A plain number is in the unit shown; a string may "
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
