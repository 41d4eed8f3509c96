"""Mesh convergence of what the telescope reports: the study behind the default mesh.

Three nested meshes per study: the default (level 1), twice (2) and four times (4) finer in
every direction (:func:`petalsim.fdst.refine.refine`: the gradings describe the lines, not the
counts, so each finer mesh contains the coarser one). From the three values
``u1, u2, u4`` the observed order ``p = log2((u1 - u2) / (u2 - u4))`` and the Richardson estimate
``u_inf = u4 + (u4 - u2) / (2^p - 1)`` (Richardson 1911; Roache 1998, ch. 5) are reported; when the
differences change sign (not yet asymptotic) the estimate is the finest value and the order is
NaN. Each row states the default mesh's error against the estimate and its change to the twice
finer mesh, the two figures the default is chosen by.

Studies:

* :func:`clamped_petal`: petal A1 alone, clamped on its hinge edge, the F-DST laminate: f1..f4
  and the rim-midpoint (Q0) deflection under 1 N along z;
* :func:`center_on_hub`: the center mirror on its clamped hub, 1 N along z at JQ0: deflection and
  f1..f3;
* :func:`telescope`: the presets' peak |Q0| and |JQ0| deformation of A1 and peak surface RMS
  of A1 and C, over a window that holds the peaks (:data:`TELESCOPE_CASES`), and the change of
  the default mesh's peaks at half the time step.

The static studies take about a minute; the telescope study hours (its finest mesh has 16 times
the elements), so ``petalsim verify`` runs it only when asked (``--telescope``).
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass


from . import mesh as fmesh
from ..laminate import Laminate
from .scenario import Scenario
from ..shell_model import ShellModel

LEVELS = (1, 2, 4)


@dataclass(frozen=True)
class ConvergenceRow:
    """One quantity over the refinement levels (SI values)."""

    study: str
    quantity: str
    unit: str
    levels: tuple
    values: tuple
    order: float
    estimate: float

    @property
    def default_error(self) -> float:
        """Relative error of the default mesh (level 1) against the estimate."""
        return abs(self.values[0] - self.estimate) / abs(self.estimate)

    @property
    def change_to_twice_finer(self) -> float:
        """Relative change from the default mesh to the twice-finer one."""
        return abs(self.values[1] - self.values[0]) / abs(self.values[1])

    def as_dict(self) -> dict:
        d = asdict(self)
        d.update(default_error=self.default_error, change_to_twice_finer=self.change_to_twice_finer)
        return d


def richardson(u1: float, u2: float, u4: float) -> tuple[float, float]:
    """Observed order and extrapolated value from three values at h, h/2, h/4."""
    d1, d2 = u1 - u2, u2 - u4
    if d2 == 0.0:
        return math.inf, u4
    if d1 == 0.0 or d1 * d2 < 0:
        return math.nan, u4
    p = math.log2(d1 / d2)
    if p <= 0.0:
        return p, u4
    return p, u4 + (u4 - u2) / (2.0 ** p - 1.0)


def _rows(study: str, names: list[tuple[str, str]], values: list[list[float]], levels) -> list[ConvergenceRow]:
    out = []
    for j, (q, unit) in enumerate(names):
        v = tuple(float(x[j]) for x in values)
        if len(v) >= 3:
            p, est = richardson(*v[:3])
        else:
            p, est = math.nan, v[-1]
        out.append(ConvergenceRow(study, q, unit, tuple(levels[:len(v)]), v, p, est))
    return out


def _laminate(sc: Scenario) -> Laminate:
    from .model import build_laminate
    return build_laminate(sc)


def refined_mesh_spec(sc: Scenario, level: int) -> dict:
    """The scenario's mesh refined ``level`` times in every direction (nested, see module doc)."""
    from .refine import refine
    m = refine(sc, level).mesh
    return {f: getattr(m, f) for f in ("center_n", "center_n_radial", "center_grading", "petal_n_radial",
                                       "petal_n_circ", "petal_grading", "hinge_grading")}


def _shell(sc: Scenario) -> dict:
    from .model import shell_options
    return shell_options(sc)


def _clamped_frequencies_and_deflection(sc, mesh, lam, clamped, n_modes, loaded):
    """The lowest ``n_modes`` frequencies [Hz] of ``mesh`` clamped at the nodes ``clamped`` and
    the z deflection [m] of the nodes ``loaded`` under 1 N along z there."""
    model = ShellModel(mesh, lam, **_shell(sc))
    model.clamp(clamped)
    f = model.modes(n_modes)[0]
    model.add_force(loaded, (0.0, 0.0, 1.0))
    return f, model.displacement(model.solve_linear(), loaded)[0, 2]


def clamped_petal(sc: Scenario | None = None, levels=LEVELS) -> list[ConvergenceRow]:
    """Petal A1 clamped on its hinge edge: f1..f4 [Hz] and the Q0 deflection under 1 N [m]."""
    sc = sc or Scenario()
    g, lam = sc.geometry, _laminate(sc)
    vals = []
    for L in levels:
        m = refined_mesh_spec(sc, L)
        mesh = fmesh.paraboloid_petal(g.focal_length, 0.5 * g.center_circumdiameter, g.aperture_radius,
                                       m["petal_n_radial"], m["petal_n_circ"], 0, m["petal_grading"],
                                       edge_fractions=fmesh.hinge_edge_fractions(
                                           m["petal_n_circ"], g.hinge_fractions, m["hinge_grading"]))
        f, w = _clamped_frequencies_and_deflection(sc, mesh, lam, mesh.node_sets["hinge_edge"], 4,
                                                   mesh.node_sets["rim_mid"])
        vals.append([*f, w])
    names = [(f"f{i + 1}", "Hz") for i in range(4)] + [("Q0 deflection, 1 N", "m")]
    return _rows("clamped petal", names, vals, levels)


def center_on_hub(sc: Scenario | None = None, levels=LEVELS) -> list[ConvergenceRow]:
    """The center mirror on its clamped hub: JQ0 deflection under 1 N [m] and f1..f3 [Hz]."""
    sc = sc or Scenario()
    g, lam = sc.geometry, _laminate(sc)
    vals = []
    for L in levels:
        m = refined_mesh_spec(sc, L)
        mesh = fmesh.paraboloid_octagon_ring(g.focal_length, 0.5 * g.center_circumdiameter, g.hub_radius,
                                              m["center_n"], m["center_n_radial"], m["center_grading"],
                                              fmesh.hinge_edge_fractions(m["center_n"], g.hinge_fractions,
                                                                         m["hinge_grading"]))
        j = int(mesh.node_sets["edge0"][m["center_n"] // 2])
        f, w = _clamped_frequencies_and_deflection(sc, mesh, lam, mesh.node_sets["hub"], 3, [j])
        vals.append([w, *f])
    names = [("JQ0 deflection, 1 N", "m")] + [(f"f{i + 1}", "Hz") for i in range(3)]
    return _rows("center on hub", names, vals, levels)


def deployed_modes(sc: Scenario | None = None, levels=(1, 2), supports=("center-fixed", "free-floating"),
                   n_elastic: int = 4) -> list[ConvergenceRow]:
    """The deployed telescope (every petal deployed, hinges locked, the stress-free mirror at rest):
    its lowest ``n_elastic`` elastic frequencies [Hz] for each support (free-floating: after the
    six rigid-body modes). Four times finer (9216 elements) takes minutes and is not the default."""
    from .model import build_model
    from .modes import modes_at_opening
    base = sc or Scenario()
    rows = []
    for support in supports:
        s0 = base.updated({"support": support})
        skip = 6 if support == "free-floating" else 0
        vals = []
        for L in levels:
            s = s0.updated({"mesh": refined_mesh_spec(s0, L)})
            f = modes_at_opening(build_model(s), None, skip + n_elastic).frequency
            vals.append(list(f[skip:]))
        names = [(f"f{skip + i + 1}", "Hz") for i in range(n_elastic)]
        rows += _rows(f"deployed telescope, {support}", names, vals, levels)
    return rows


def deployed_mirror(sc: Scenario | None = None, levels=LEVELS, count: int = 8) -> list[ConvergenceRow]:
    """The deployed mirror on its clamped hub, every hinge locked (:func:`petalsim.fdst.deployed.deployed_stiffness`):
    its ``count`` lowest frequencies [Hz] and the z deflections [m] under 1 N at Q0 and at JQ0, on
    the nested refinements ``levels`` of the scenario's mesh (:func:`petalsim.fdst.refine.refine`)."""
    from .deployed import deployed_stiffness
    from .refine import refine
    base = sc or Scenario()
    vals = []
    for L in levels:
        d = deployed_stiffness(refine(base, L), count)
        vals.append([*d.frequency, d.q0_deflection, d.jq0_deflection])
    names = [(f"f{i + 1}", "Hz") for i in range(count)] + [("Q0 deflection, 1 N at Q0", "m"),
                                                            ("JQ0 deflection, 1 N at JQ0", "m")]
    return _rows("deployed mirror, center-fixed", names, vals, levels)


#: telescope cases: (preset, simulated window [s], refinement levels). The elastic hinge's peaks
#: fall at 0.05-0.07 s (after its release), identical over its first second; the servo's at
#: 4.3 s (the deceleration of the cycloidal law), and after 6 s everything stays below 3% of
#: them (on the default mesh over the preset's 10 s). Four times finer is 16 times the elements
#: and the servo's 6 s at that level is not run: its cost grows beyond a CI run.
TELESCOPE_CASES = (("elastic-hinge", 0.15, (1, 2, 4)), ("servo", 6.0, (1, 2)))


def telescope_peaks(sc: Scenario) -> dict:
    """Run ``sc`` (no files) and return the peak |Q0|, |JQ0| of A1 and peak surface RMS of A1
    and C [m], the run's status and its wall time [s]."""
    from .stream import run_scenario
    peaks = {"q0": 0.0, "jq0": 0.0, "rms_A1": 0.0, "rms_C": 0.0}

    def on_output(frame):
        v = frame.values
        peaks["q0"] = max(peaks["q0"], abs(float(v["q0_deformation"][0])))
        peaks["jq0"] = max(peaks["jq0"], abs(float(v["jq0_deformation"][0])))
        peaks["rms_A1"] = max(peaks["rms_A1"], float(v["surface_rms"][1]))
        peaks["rms_C"] = max(peaks["rms_C"], float(v["surface_rms"][0]))

    t0 = time.perf_counter()
    res = run_scenario(sc, on_output=on_output)
    return dict(peaks, status=res.status, message=res.message, wall_s=time.perf_counter() - t0,
                steps=res.n_steps)


PEAKS = (("q0", "peak |Q0| deformation, A1"), ("jq0", "peak |JQ0| deformation, A1"),
         ("rms_A1", "peak surface RMS, A1"), ("rms_C", "peak surface RMS, C"))


def _scenario(name: str, t_end: float, level: int, dt_factor: float = 1.0) -> Scenario:
    from .presets import get_preset
    base = get_preset(name)
    return base.updated({"mesh": refined_mesh_spec(base, level),
                         "simulation": {"t_end": t_end, "dt": base.simulation.dt * dt_factor},
                         "output": {"vtu_every": 0, "plots": False}})


def telescope(cases=TELESCOPE_CASES, progress=None) -> tuple[list, list]:
    """The telescope study: rows (the levels of each case, and the default mesh at half the
    step as its own row) and the per-run records (preset, level, dt, peaks, wall time, status)."""
    rows, runs = [], []
    for name, t_end, levels in cases:
        vals = []
        for L in levels:
            if progress:
                progress(f"{name} {t_end:g} s, mesh level {L}")
            sc = _scenario(name, t_end, L)
            r = telescope_peaks(sc)
            runs.append(dict(preset=name, t_end=t_end, level=L, dt=sc.simulation.dt, **r))
            if r["status"] != "completed":
                break
            vals.append([r[k] for k, _ in PEAKS])
        rows += _rows(f"{name} ({t_end:g} s)", [(q, "m") for _, q in PEAKS], vals, levels)
        if progress:
            progress(f"{name} {t_end:g} s, default mesh, half the step")
        sc = _scenario(name, t_end, 1, 0.5)
        r = telescope_peaks(sc)
        runs.append(dict(preset=name, t_end=t_end, level=1, dt=sc.simulation.dt, **r))
        if vals and r["status"] == "completed":
            rows += [StepRow(f"{name} ({t_end:g} s)", q, "m", vals[0][i], r[k])
                     for i, (k, q) in enumerate(PEAKS)]
    return rows, runs


@dataclass(frozen=True)
class StepRow:
    """A quantity on the default mesh at the preset's step and at half of it."""

    study: str
    quantity: str
    unit: str
    value: float
    value_half_step: float

    @property
    def change_at_half_step(self) -> float:
        return abs(self.value_half_step - self.value) / abs(self.value_half_step)

    def as_dict(self) -> dict:
        d = asdict(self)
        d["change_at_half_step"] = self.change_at_half_step
        return d


MESH_HEADER = ("study", "quantity", "default", "2x finer", "4x finer", "order", "Richardson",
               "default vs estimate", "default vs 2x")
STEP_HEADER = ("study", "quantity", "default mesh, preset step", "half the step", "change")


def table_cells(rows: list) -> tuple[list, list]:
    """The cells (strings, display units) of the mesh rows (:data:`MESH_HEADER`) and of the
    half-step rows (:data:`STEP_HEADER`) of ``rows``."""
    mesh, step = [], []
    for r in rows:
        if isinstance(r, StepRow):
            scale, unit = _display(r.unit, abs(r.value))
            step.append([r.study, f"{r.quantity} [{unit}]", f"{r.value * scale:.4g}",
                         f"{r.value_half_step * scale:.4g}", f"{100 * r.change_at_half_step:.2f}%"])
            continue
        scale, unit = _display(r.unit, max(abs(v) for v in r.values))
        vals = [f"{v * scale:.4g}" for v in r.values] + ["-"] * (3 - len(r.values))
        order = "-" if not math.isfinite(r.order) else f"{r.order:.2f}"
        mesh.append([r.study, f"{r.quantity} [{unit}]", *vals, order, f"{r.estimate * scale:.4g}",
                     f"{100 * r.default_error:.2f}%", f"{100 * r.change_to_twice_finer:.2f}%"])
    return mesh, step


def format_table(rows: list) -> str:
    """A Markdown table: values at each level, order, estimate, default error and change (and,
    for the half-step rows, the two values and their difference)."""
    mesh, step = table_cells(rows)

    def md(header, cells):
        return ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"] + \
            ["| " + " | ".join(c) + " |" for c in cells]
    lines = md(MESH_HEADER, mesh)
    if step:
        lines += [""] + md(STEP_HEADER, step)
    return "\n".join(lines)


def _display(unit: str, size: float) -> tuple[float, str]:
    if unit != "m":
        return 1.0, unit
    if size >= 1e-3:
        return 1e3, "mm"
    if size >= 1e-6:
        return 1e6, "um"
    return 1e9, "nm"
