"""The F-DST scenario: every run parameter of the telescope, with units, defaults and checks (one schema; long for its documented fields).

Workflow::

    import petalsim as ps
    sc = ps.load_scenario("my_run.toml")         # or Scenario.from_dict({...}), or a preset
    sc.geometry.aperture_radius                  # 0.5   (SI inside: m, kg, s, rad, Pa, N m/rad)
    sc.deploying                                 # ('A1',)
    sc.save("copy.toml")                         # reads back to an equal Scenario

The dataclasses below are declared with :func:`petalsim.schema.param`; parsing, validation, the
TOML form and the ``petalsim schema`` listing come from :mod:`petalsim.schema`. In a file, a
quantity is a plain number in the field's display unit (``petalsim schema`` states it: mm, deg, s,
N mm/deg, ...) or a string with its own unit (``"0.5 m"``, ``"85 deg"``). The parameters and the
assumptions behind their defaults are documented in ``docs/model.md``.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from .. import materials
from ..errors import InputError
from ..solvers.options import LINEAR_SOLVERS
from ..schema import (NON_NEGATIVE, POSITIVE, Choice, Document, Range, format_schema as _format,
                      load, param, same_rows, schema_fields, show as _show, si as _q)
from .drive_laws import RISES, DriveLaw, shaper
from .names import PETALS

__all__ = ["Scenario", "Geometry", "Mass", "Ply", "LaminateSpec", "MeshSpec", "Petal", "Petals",
           "ElasticHinge", "Servo", "Simulation", "Output", "Optics", "Modes", "Hcm", "PETALS", "load_scenario",
           "format_schema", "servo_motion"]

MATERIALS = {"T300/5208": materials.T300_5208}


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
        if not self.aperture_radius >= 1.1 * 0.5 * self.center_circumdiameter:
            raise InputError(f"{path}.center_circumdiameter: must be <= 2 x {path}.aperture_radius / 1.1 = "
                             f"{_show(2 * self.aperture_radius / 1.1, 'mm')} (a petal must reach at least 10% "
                             f"of the octagon's circumradius beyond its corners), got "
                             f"{_show(self.center_circumdiameter, 'mm')}")
        apothem = 0.5 * self.center_circumdiameter * math.cos(math.pi / 8)
        if not self.hub_radius >= 0.05 * apothem:
            raise InputError(f"{path}.hub_radius: must be >= 0.05 x the center octagon's apothem = "
                             f"{_show(0.05 * apothem, 'mm')} (a smaller hub leaves the innermost shell "
                             f"elements too distorted), got {_show(self.hub_radius, 'mm')}")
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
    center_grading: float = param(1.3 ** 6, unit="1", check=Range(1.0, 20.0),
                                  doc="center mirror: growth of the radial steps from the hub circle to the octagon edge, last step over first in the limit of fine meshes (1 = equal steps; it describes the line, not the count, so refined meshes are nested)")
    petal_n_radial: int = param(6, check=Range(1.0), doc="petal subdivisions from hinge edge to rim")
    petal_n_circ: int = param(8, check=Range(2.0), doc="petal subdivisions along the hinge edge; even")
    petal_grading: float = param(1.3 ** 6, unit="1", check=Range(1.0, 20.0),
                                 doc="petal: growth of the radial steps from the hinge edge to the rim, last step over first in the limit of fine meshes (1 = equal steps; nested under refinement)")
    hinge_grading: float = param(1.0, unit="1", check=Range(1.0, 20.0),
                                 doc="growth of the steps along every hinge edge (center and petal side) away from the two hinge points, where the bonded segment ends: each free end and each half of the bonded segment is graded from its hinge point (1 = equal steps; nested under refinement)")
    quadrature: int = param(3, check=Range(3.0, 8.0), doc="shell quadrature: n x n Gauss points per element (3: the telescope's frequencies and deflections within 0.2% of 4 x 4 and 6 x 6; 2 x 2 leaves spurious zero-energy modes)")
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
    method: str = param("ancf-shell", check=Choice(("ancf-shell", "ancf-plate", "hcm")),
                        doc="ancf-shell = nonlinear ANCF shell on the paraboloid; ancf-plate = the paper's ANCF plate: the same plan outline and laminate as a flat stress-free plate in the plane of its hinge line (curvature ignored); hcm = hybrid coordinate method: the petal's hinge bracket as a floating reference frame carrying hcm.n_modes fixed-interface modes of the shell (linear elasticity, full inertia coupling)")


def _petal(fold):
    return lambda: Petal(fold=fold)


@dataclass(frozen=True)
class Center:
    """The center sub-mirror C (the octagon on its hub)."""
    method: str = param("ancf-shell", check=Choice(("ancf-shell", "hcm")),
                        doc="ancf-shell = nonlinear ANCF shell; hcm = hybrid coordinate method: the hub (the spacecraft when free-floating) as the floating reference frame, carrying hcm.n_modes modes clamped on the hub and at the eight hinge brackets plus six static constraint modes per bracket (Craig-Bampton); the brackets are welded to their edge segments' markers")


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

    @classmethod
    def _schema_rows(cls, path, petals):
        return same_rows(path, PETALS, {n: schema_fields(Petal, "", petals[n], collapse=False)
                                        for n in PETALS})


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
    the rises ``theta(t) = theta0 (1 - s(t/T))`` of :mod:`petalsim.fdst.drive_laws` (cycloidal
    ``s = tau - sin(2 pi tau)/(2 pi)``, poly345, poly4567), optionally convolved with an input
    shaper (ZV, ZVD, EI) tuned to a mode; constant-rate ``theta = max(theta0 - rate t, 0)``;
    table: monotone cubic (PCHIP) through the points.
    """
    law: str = param("cycloidal", check=Choice(("cycloidal", "poly345", "poly4567", "constant-rate", "table")),
                     doc="hinge-angle law: a smooth rise (cycloidal; poly345 = 3-4-5 polynomial; poly4567 = 4-5-6-7 polynomial, zero jerk at both ends), constant-rate, or table")
    duration: float = param(85.0 / 15.0, unit="s", check=POSITIVE,
                            doc="cycloidal, poly345 and poly4567 laws: time T to deploy, the shaper's length included (zero rate at both ends; default 85/15 s)")
    rate: float = param(_q(15, "deg/s"), unit="deg/s", check=POSITIVE, doc="constant-rate law: hinge rate")
    table: tuple[tuple[float, float], ...] = param((), unit=("s", "deg"),
                                                   doc="table law: [time, hinge angle] rows, times strictly increasing from 0, the first angle equal to the petal's fold angle")
    shaper: str = param("none", check=Choice(("none", "zv", "zvd", "ei")),
                        doc="input shaper convolved with the rise (Singer & Seering 1990): zv, zvd (robust to a frequency error), ei (extra-insensitive, 5% at the design frequency), or none")
    shaper_frequency: float = param(4.0, unit="Hz", check=POSITIVE,
                                    doc="shaper: the frequency of the mode it leaves at rest (e.g. the deployed petal's first mode, petalsim modes --deployed)")
    shaper_damping: float = param(0.0, unit="1", check=Range(0.0, 1.0, hi_open=True),
                                  doc="shaper: damping ratio of that mode")

    def _check(self, path):
        if self.shaper != "none":
            if self.law not in RISES:
                raise InputError(f"{path}.shaper: shapes a smooth rise ({', '.join(RISES)}), not "
                                 f"{path}.law = {self.law!r}")
            length = shaper(self.shaper, self.shaper_frequency, self.shaper_damping).length
            if not self.duration > length:
                raise InputError(f"{path}.duration: must exceed the {self.shaper} shaper's length "
                                 f"{_show(length, 's')} at {path}.shaper_frequency = "
                                 f"{self.shaper_frequency:g} Hz, got {_show(self.duration, 's')}")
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
    rho_inf: float = param(0.8, unit="1", check=Range(0.0, 1.0),
                           doc="generalized-alpha spectral radius at infinite frequency (1 = no numerical damping; the thin shells' unresolved high modes decay by this factor per step, see docs/model.md)")
    step_control: str = param("fixed", check=Choice(("fixed", "adaptive")),
                              doc="fixed: every step dt (halved where Newton fails); adaptive: steps from a local error estimate, dt the first, ending at the drives' breakpoints, the outputs (every output.every x dt) interpolated inside them")
    tolerance: float = param(1e-6, unit="1", check=POSITIVE,
                             doc="adaptive steps: local error per step, relative to the mirror's size for positions and to 1 for slopes (RMS over the coordinates)")
    linear_solver: str = param("auto", check=Choice(LINEAR_SOLVERS),
                               doc="sparse LU of the Newton matrix: auto = pardiso when petalsim[pardiso] is installed, else superlu (they agree to the Newton tolerance)")
    reproducible: bool = param(False, doc="the same results bit for bit on every rerun at the same thread count (other thread counts: to round-off): the Newton matrix's reuse decided by counted work (a factorization = 30 iterations) instead of measured time, PARDISO in its reproducible mode (its solves about twice as dear). Otherwise reruns agree to the Newton tolerance while they take the same steps, and to the time-discretization error where the machine's load moves a step cut")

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
class Hcm:
    """The hybrid coordinate method's sub-mirrors (``petals.Ak.method``, ``center.method = "hcm"``)."""
    n_modes: int = param(12, check=Range(0.0, 200.0), doc="fixed-interface modes of each hcm sub-mirror clamped on its interfaces (a petal: its hinge bracket; C: the hub and the eight brackets, plus 48 static constraint modes), lowest first (0: a rigid petal)")


@dataclass(frozen=True)
class Optics:
    """Optics of the deployed aperture, per output frame (definitions in docs/model.md)."""
    enabled: bool = param(True, doc="compute the optics (Zernike terms, wavefront error, Strehl ratio, petal co-phasing errors, surface maps) at every deployed output")
    wavelength: float = param(_q(633, "nm"), unit="nm", check=POSITIVE,
                              doc="wavelength of the Strehl ratio")
    n_zernike: int = param(36, check=Range(3.0, 105.0), doc="Noll Zernike terms fitted to the surface error (1 = piston)")
    psf: bool = param(False, doc="also compute the Strehl ratio from an FFT point-spread function of the pupil at every output")
    pupil_samples: int = param(128, check=Range(32.0, 512.0), doc="pixels across the aperture diameter of the pupil grid (surface maps and the PSF)")
    map_times: tuple[float, ...] = param((), unit="s", check=NON_NEGATIVE, empty_ok=True,
                                         doc="times of the surface error maps written to results.nc and plotted (the nearest deployed output; empty: the last output)")


@dataclass(frozen=True)
class Modes:
    """Natural frequencies and mode shapes of the constrained system along the run."""
    every: float = param(0.0, unit="s", check=NON_NEGATIVE,
                         doc="linearize and compute the modes every this much simulated time (0: never during a run)")
    at_angles: tuple[float, ...] = param((), unit="deg", check=Range(0.0, 180.0), empty_ok=True,
                                         doc="also compute the modes when the deploying petals' largest opening angle first reaches each of these angles")
    count: int = param(12, check=Range(1.0, 200.0), doc="number of lowest modes computed")


@dataclass(frozen=True)
class Scenario(Document):
    """One F-DST run: telescope, laminate, mesh, support, petals and drives, time integration."""
    name: str = param("scenario", doc="label of the run (written into results.nc)")
    description: str = param("", doc="one line saying what the run is")
    support: str = param("center-fixed", check=Choice(("center-fixed", "free-floating")),
                         doc="center-fixed: the center mirror's hub is clamped; free-floating: nothing is fixed, no external force (the hub is part of the spacecraft body)")
    geometry: Geometry = param(doc="mirror, shaft and satellite geometry", factory=Geometry)
    mass: Mass = param(doc="rigid-part masses", factory=Mass)
    laminate: LaminateSpec = param(doc="mirror laminate", factory=LaminateSpec)
    mesh: MeshSpec = param(doc="shell meshes", factory=MeshSpec)
    center: Center = param(doc="the center mirror", factory=Center)
    petals: Petals = param(doc="the eight petals", factory=Petals)
    elastic: ElasticHinge = param(doc="elastic hinge parameters", factory=ElasticHinge)
    servo: Servo = param(doc="servo law parameters", factory=Servo)
    simulation: Simulation = param(doc="time integration", factory=Simulation)
    output: Output = param(doc="output cadence", factory=Output)
    hcm: Hcm = param(doc="hybrid coordinate method", factory=Hcm)
    optics: Optics = param(doc="optics of the deployed aperture", factory=Optics)
    modes: Modes = param(doc="modal analysis along the run", factory=Modes)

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
        sim = self.simulation
        steps = (f"adaptive steps at tolerance {sim.tolerance:g}" if sim.step_control == "adaptive"
                 else f"dt {sim.dt * 1e3:g} ms")
        return (f"{dep} by {'/'.join(drives) or 'nothing'}, {self.support}, "
                f"t_end {sim.t_end:g} s, {steps}")

    def _toml_header(self) -> str:
        return (f"petalsim scenario: {self.summary()}\n"
                "A plain number is in the unit in the comment after it; a string may carry its "
                "own unit (\"0.5 m\").\nEvery key: petalsim schema")


def load_scenario(path) -> Scenario:
    """Read and validate a scenario TOML file. Raises InputError (one line) on any problem."""
    return load(Scenario, path, kind="scenario")


def format_schema(markdown: bool = False) -> str:
    """The ``petalsim schema`` listing (plain text, or a Markdown table)."""
    return _format(Scenario, "petalsim scenario schema", markdown)


@functools.lru_cache(maxsize=64)
def drive_law(servo: Servo) -> DriveLaw:
    """The servo's rise law (a rise, shaped if the servo says so) as a :class:`DriveLaw`."""
    sh = None if servo.shaper == "none" else shaper(servo.shaper, servo.shaper_frequency, servo.shaper_damping)
    return DriveLaw(servo.law, float(servo.duration), sh)


def servo_breakpoints(servo: Servo, fold_angle: float) -> tuple[float, ...]:
    """Times [s] after the drive starts where :func:`servo_motion` is not smooth: the start,
    the end of the motion, a shaped law's shifted starts and ends and, for a table, its knots (a
    PCHIP's second derivative jumps there)."""
    if servo.law in RISES:
        return drive_law(servo).breakpoints()
    if servo.law == "constant-rate":
        return (0.0, float(fold_angle / servo.rate))
    return (0.0,) + tuple(float(t) for t, _ in servo.table)


def servo_motion(servo: Servo, fold_angle: float, t: float) -> tuple[float, float, float]:
    """Prescribed hinge angle still to go, its rate and acceleration at time ``t`` [s] after the
    drive starts: ``(theta [rad], dtheta/dt [rad/s], d2theta/dt2 [rad/s^2])``."""
    th0 = fold_angle
    if t <= 0.0:
        return th0, 0.0, 0.0
    if servo.law == "cycloidal" and servo.shaper == "none":
        T = servo.duration
        if t >= T:
            return 0.0, 0.0, 0.0
        s = 2.0 * math.pi * t / T
        return (th0 * (1.0 - t / T + math.sin(s) / (2.0 * math.pi)),
                -th0 / T * (1.0 - math.cos(s)), -th0 / T ** 2 * 2.0 * math.pi * math.sin(s))
    if servo.law in RISES:
        if t >= servo.duration:
            return 0.0, 0.0, 0.0
        s, v, a = drive_law(servo)(t)
        return th0 * (1.0 - s), -th0 * v, -th0 * a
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

