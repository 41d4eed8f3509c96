"""Run an F-DST scenario: build the model, integrate, stream the user's quantities, write files.

Two entry points:

* :func:`run` (``petalsim.run``): the run-and-write call. It takes a :class:`Scenario`, a TOML
  file or a preset name, returns the results as an :class:`xarray.Dataset` and, given ``out``,
  writes exactly what ``petalsim run`` writes::

      out/results.nc          time series (written as the run goes; status, stop_reason)
      out/scenario.toml       the complete scenario
      out/plots/*.png         one plot per quantity group
      out/vtu/mirror.pvd      ParaView animation (+ out/vtu/mirror_XXXX.vtu frames)

* :func:`run_scenario`: the streaming core. It integrates with the index-3 generalized-alpha
  scheme and calls ``on_output(frame)`` for every output step with the values of
  :data:`petalsim.fdst.metrics.VARIABLES` (SI), in time order, the frames made in groups of
  :data:`OUTPUT_BATCH` output states (and the last ones when the run ends). A run that fails
  (Newton divergence) or is stopped returns what it computed and why.
"""
from __future__ import annotations

import dataclasses
import logging
import time as _time
import traceback
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..solvers.generalized_alpha import GeneralizedAlpha, Integrator, NewtonOptions, StepControl
from ..solvers.status import Status
from .names import PETALS, SUBMIRRORS
from .model import build_model
from .observer import FdstObserver

log = logging.getLogger(__name__)

#: output states whose frames are made together: their shells' strain energies and their
#: sub-mirrors' quadrature points and surface RMS in one compiled call per thread (0.67 -> 0.41
#: and 0.31 -> 0.20 ms per state on the telescope; the mechanics, reactions and modes are taken
#: from each state as it comes); frames reach ``on_output`` in groups of this many (0.16 s
#: simulated at the presets' output interval; a killed process loses up to this many)
OUTPUT_BATCH = 16

#: what a run writes into its output folder (``--force`` replaces these, nothing else)
OUTPUTS = ("results.nc", "results.nc.tmp", "scenario.toml", "traceback.txt", "plots", "vtu", "modes.nc",
           "modes.vtu")


@dataclass
class Frame:
    """One output step: ``time`` [s], ``step`` (steps taken), ``values`` (name -> array, SI),
    ``surface`` = (points, displacement, deformation) each (n, 3) [m] or None, on the first
    frame ``mesh_cells`` = (quads (n_q, 4), submirror id (n_q,): 0 = C, 1..8 = A1..A8), the
    aperture's ``surface_map`` (a :class:`~petalsim.fdst.optics.SurfaceMap`) at a map time
    (``optics.map_times``)
    and the ``modes`` (a :class:`~petalsim.fdst.modes.ModalState`) at a modes time."""

    time: float
    step: int
    values: dict
    surface: tuple | None = None
    mesh_cells: tuple | None = None
    surface_map: object | None = None          # a SurfaceMap at a map time (optics.map_times)
    modes: object | None = None                # a ModalState at a modes time (modes.every)


@dataclass
class RunSummary:
    status: str            # "completed", "failed" or "interrupted"
    message: str
    n_steps: int
    wall_time: float
    frames: int = 0
    final: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    final_map: tuple | None = None      # (time [s], SurfaceMap) of the last deployed output
    zernike_condition: float = float("nan")
    modal_seconds: float = 0.0


#: a factorization's cost in Newton iterations for ``simulation.reproducible`` runs
#: (:class:`NewtonOptions` ``factorization_cost``)
REPRODUCIBLE_COST = 30.0


def run_scenario(scenario, *, on_output=None, should_stop=None, newton: NewtonOptions | None = None,
                 model=None) -> RunSummary:
    """Build (unless ``model``, from :func:`build_checked`, is given) and integrate ``scenario``;
    stream :class:`Frame` objects to ``on_output``. With ``optics.map_times`` empty the surface
    map of the last deployed output is in ``summary.final_map`` (time, map). ``newton``: the
    Newton options instead of the scenario's (its ``linear_solver``; with
    ``simulation.reproducible`` a ``factorization_cost`` left at ``None`` is set to
    :data:`REPRODUCIBLE_COST`)."""
    t_wall = _time.perf_counter()
    model = build_checked(scenario) if model is None else model
    problem = model.system.compile()
    obs = FdstObserver(model)
    sim, out = scenario.simulation, scenario.output
    control = StepControl(sim.tolerance) if sim.step_control == "adaptive" else None
    newton = newton or NewtonOptions(linear_solver=sim.linear_solver)
    if sim.reproducible and newton.factorization_cost is None:
        newton = dataclasses.replace(newton, factorization_cost=REPRODUCIBLE_COST)
    integ = Integrator(problem, GeneralizedAlpha(sim.rho_inf), newton, control)
    n_frames = [0]
    last = {}
    map_times = sorted(scenario.optics.map_times)
    last_deployed = [None]
    modal = _ModesSchedule(model, problem, scenario.modes, obs)

    # A state's mechanics, constraint reactions and modes are taken when the integrator hands
    # it over (the switched constraints, a release or a latch, are those of that moment); its
    # shells' strain energy and surface figures, pure functions of the coordinates, are computed
    # for OUTPUT_BATCH states at a time and the frames made then, in order.
    deferred_energy = problem.has_shell_group

    def emit(st, info, outputs, modes, shell_strain_energy, surfaces):
        if shell_strain_energy is not None:
            outputs["potential_energy"] += shell_strain_energy
            outputs["energy"] += shell_strain_energy
        with_surface = out.vtu_every > 0 and n_frames[0] % out.vtu_every == 0
        vals, surface = obs(st.t, st.q, st.v, st.acc, outputs, info.newton_iterations, with_surface,
                            surfaces)
        frame = Frame(float(st.t), info.step, vals, surface,
                      obs.mesh_cells() if n_frames[0] == 0 else None)
        if obs.aperture_state is not None:
            last_deployed[0] = (float(st.t), obs.aperture_state)
            if map_times and st.t >= map_times[0] - 0.5 * sim.dt * out.every:
                while map_times and st.t >= map_times[0] - 0.5 * sim.dt * out.every:
                    map_times.pop(0)
                frame.surface_map = obs.optics.surface_map(obs.map_points())
        frame.modes = modes
        n_frames[0] += 1
        last.clear()
        last.update(vals, time=float(st.t))
        if on_output is not None:
            on_output(frame)

    pending = []        # (state, info, outputs, modes) not yet made frames (see OUTPUT_BATCH)

    def flush():
        if not pending:
            return
        Q = np.array([item[0].q for item in pending])
        energies = problem.shell_strain_energies(Q) if deferred_energy else None
        surfaces = obs.surfaces_of_states(Q)
        for k in range(len(surfaces)):
            st, info, outputs, modes = pending.pop(0)     # (one at a time: an error keeps the rest)
            emit(st, info, outputs, modes, None if energies is None else energies[k], surfaces[k])

    def hook(st, info):
        st = dataclasses.replace(st, q=st.q.copy(), v=st.v.copy(), acc=st.acc.copy(), lam=st.lam.copy())
        outputs = problem.output(st.t, st.q, st.v, st.acc, st.lam,
                                 0.0 if deferred_energy else None)     # (the shells' added later)
        if info.constraint_violation is not None:      # interpolated: the solver's violation
            outputs["constraint_violation"] = info.constraint_violation
        modes = modal(st, np.asarray(outputs["joint_angle"], float))
        pending.append((st, info, outputs, modes))
        if len(pending) >= OUTPUT_BATCH:
            flush()
        return bool(should_stop and should_stop())

    try:
        rec = integ.run(problem.q0, problem.v0, sim.t_end, sim.dt, out.every, on_output=hook, keep_states=False)
    except BaseException:
        try:                        # what was computed before the failure is kept ...
            flush()
        except Exception as exc:    # ... unless making it fails too: the first error is the one
            log.warning("%d outputs before the failure were lost (%s: %s)", len(pending),
                        type(exc).__name__, exc)
        raise
    flush()
    if rec.status is Status.STOPPED:
        status, message = "interrupted", f"stopped by the user at t = {last.get('time', 0.0):.4g} s"
    elif rec.status.success:
        status, message = "completed", f"reached t_end = {sim.t_end:g} s"
    else:
        status, message = "failed", rec.message
    summary = RunSummary(status, message, int(rec.stats.get("n_steps", 0)),
                         _time.perf_counter() - t_wall, n_frames[0], dict(last),
                         dict(rec.stats, linear_solver=integ.linear_solver))
    if not scenario.optics.map_times and last_deployed[0] is not None:
        t_map, state = last_deployed[0]
        summary.final_map = (t_map, obs.optics.surface_map(obs.map_points(state)))
    summary.zernike_condition = obs._optics.zfit.condition if obs._optics is not None else float("nan")
    summary.modal_seconds = modal.seconds
    return summary


class _ModesSchedule:
    """The modal analyses of a run: at t = 0 and every ``modes.every`` of simulated time after
    (none with 0), and at the first output where the deploying petals' largest opening angle
    reaches each of ``modes.at_angles``; a failed analysis is logged and gives NaN frequencies,
    the run goes on."""

    def __init__(self, model, problem, spec, observer=None):
        self.every, self.count = float(spec.every), int(spec.count)
        self.next = 0.0 if self.every > 0 else np.inf
        self.angles = sorted(spec.at_angles)
        sc = model.scenario
        self.moving = np.array([sc.petals[n].drive != "hold" for n in PETALS])
        self.seconds = 0.0          # wall time spent in the analyses
        self.analysis = None
        if self.every > 0 or self.angles:
            from .modes import ModalAnalysis
            self.analysis = ModalAnalysis(model, problem, observer)

    def _due(self, t, opening) -> bool:
        due = False
        if t >= self.next - 1e-9 * max(self.every, 1.0):
            due = True
            while self.next <= t + 1e-9 * max(self.every, 1.0):
                self.next += self.every
        if self.angles and self.moving.any():
            reached = float(np.max(np.asarray(opening, float)[self.moving]))
            while self.angles and reached >= self.angles[0] - 1e-12:
                self.angles.pop(0)
                due = True
        return due

    def __call__(self, st, opening):
        if self.analysis is None or not self._due(st.t, opening):
            return None
        t0 = _time.perf_counter()
        try:
            return self.analysis(st.t, st.q, st.v, st.acc, st.lam, self.count, opening)
        except Exception as exc:              # a modal failure must not stop the run
            log.warning("modes at t = %.4g s failed (%s: %s); recorded as NaN", st.t,
                        type(exc).__name__, exc)
            from .modes import ModalState
            return ModalState(float(st.t), np.asarray(opening, float), np.full(self.count, np.nan),
                              np.full((self.count, 10), np.nan), None, None)
        finally:
            self.seconds += _time.perf_counter() - t0


# ---------------------------------------------------------------------------------------- run
def build_checked(sc):
    """:func:`~petalsim.fdst.model.build_model`, with a model the scenario's numbers cannot build
    (e.g. a mesh element too distorted for the shell element) reported as an InputError naming
    the fields that shape the meshes; a linear solver that is not installed is reported first."""
    from ..solvers.linalg import resolve_linear_solver
    try:
        resolve_linear_solver(sc.simulation.linear_solver)
    except InputError as exc:
        raise InputError(f"simulation.{exc}") from None
    try:
        return build_model(sc)
    except InputError as exc:
        if str(exc).startswith("hcm."):
            raise
        raise InputError(f"geometry / mesh: the scenario's shell meshes cannot be built ({exc}); "
                         "change geometry.hub_radius, geometry.center_circumdiameter, "
                         "geometry.aperture_radius or the mesh.* counts and ratios") from None


def resolve_scenario(scenario, t_end=None):
    """A validated :class:`Scenario` from a Scenario, a TOML path or a preset name (and an
    optional end time [s] that overrides ``simulation.t_end``)."""
    from .scenario import Scenario, load_scenario
    from .presets import PRESETS, get_preset
    if isinstance(scenario, Scenario):
        sc = scenario
    elif isinstance(scenario, (str, Path)):
        name = str(scenario)
        if name in PRESETS:
            sc = get_preset(name)
        elif Path(name).suffix == ".toml" or Path(name).exists():
            sc = load_scenario(name)
        else:
            raise InputError(f"scenario: {name!r} is neither a preset ({', '.join(PRESETS)}) nor a "
                             "scenario file")
    else:
        raise InputError(f"scenario: expected a Scenario, a TOML file or a preset name, got {scenario!r}")
    if t_end is not None:
        try:
            sc = sc.updated({"simulation": {"t_end": float(t_end)}})
        except (InputError, TypeError, ValueError) as exc:
            raise InputError(f"t_end: {exc}") from None
    return sc


def prepare_output(out, force: bool = False) -> Path:
    """The output folder, created if needed. One that holds files already is refused (one line
    naming it) unless ``force``, which removes what an earlier run wrote there (:data:`OUTPUTS`)."""
    from ..io.folders import output_folder
    out, exists = output_folder(out)
    if not exists:
        out.mkdir()
        return out
    if any(out.iterdir()):
        if not force:
            raise InputError(f"out: {out} is not empty; choose another folder or replace its results "
                             "with force=True (--force)")
        import shutil
        for name in OUTPUTS:
            p = out / name
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()
    return out


def run(scenario, out=None, *, t_end=None, progress=False, vtu=True, plots=True, force=False,
        should_stop=None, newton: NewtonOptions | None = None):
    """Run a deployment and return its results as an :class:`xarray.Dataset`.

    Parameters
    ----------
    scenario
        A :class:`~petalsim.fdst.scenario.Scenario`, a scenario TOML file or a preset name.
    out
        Folder to write into (see the module docstring for the layout); ``None`` writes nothing.
        A folder with files in it is refused unless ``force``.
    t_end
        End time [s] instead of the scenario's ``simulation.t_end`` (a quick look).
    progress
        Show a progress bar on stderr (True), or call ``progress(time, step)`` at every output.
    vtu, plots
        Write the ParaView animation (if ``output.vtu_every`` > 0) and the PNG plots (if
        ``output.plots``); only with ``out``.
    should_stop
        Called at every output; returning True stops the run (status ``interrupted``).

    Returns
    -------
    The Dataset of :data:`petalsim.fdst.metrics.VARIABLES` over ``time``, with attributes
    ``status`` (completed, failed, interrupted), ``stop_reason``, ``wall_time`` [s], ``n_steps``,
    the scenario as TOML, and the run summary (``summary_*``, see :func:`summarize`). A failed
    run returns (and writes) what it computed; an unexpected error writes ``traceback.txt`` and
    is raised after the results are closed.
    """
    from .. import __version__
    from ..io.netcdf import ResultsWriter
    from ..io.vtk import MirrorAnimation
    from ..optics import zernike_name
    from .metrics import VARIABLES
    from .optics import set_phase_step_attr, set_sampling_attrs
    sc = resolve_scenario(scenario, t_end)
    if not sc.deploying:
        warnings.warn(f"scenario {sc.name!r}: no petal deploys (every drive is 'hold'); the run only "
                      "holds the folded mirror", stacklevel=2)
    model = build_checked(sc)                 # refused before anything is written
    folder = prepare_output(out, force) if out is not None else None
    if folder is not None:
        sc.save(folder / "scenario.toml")
    attrs = {"title": f"petalsim F-DST deployment: {sc.name}", "scenario_name": sc.name,
             "scenario_description": sc.description, "scenario": sc.to_toml(),
             "petalsim_version": __version__,
             "rigid_body_modes": 6 if sc.support == "free-floating" else 0,
             "units_convention": "SI (m, kg, s, rad, N, J); each variable's units attribute"}
    n_z = sc.optics.n_zernike
    writer = ResultsWriter(None if folder is None else folder / "results.nc", VARIABLES, attrs=attrs,
                           coords={"petal": PETALS, "submirror": SUBMIRRORS,
                                   "noll": tuple(range(1, n_z + 1))})
    writer.set_static("zernike_name", ("noll",), np.array([zernike_name(j) for j in range(1, n_z + 1)], dtype=object),
                      "1", "name of the Noll term")
    set_sampling_attrs(writer, sc.optics)
    extras = _Extras(writer, sc.optics.pupil_samples)
    anim = None
    if folder is not None and vtu and sc.output.vtu_every > 0:
        (folder / "vtu").mkdir()
        anim = MirrorAnimation(folder / "vtu")
    bar = None
    if progress is True:
        from ..progress import ProgressBar
        bar = ProgressBar(sc.simulation.t_end)
    dt = sc.simulation.dt

    def on_output(frame):
        writer.append(frame.time, frame.values)
        extras.add(frame)
        if anim is not None and frame.mesh_cells is not None and anim.quads is None:
            anim.set_mesh(*frame.mesh_cells, names=SUBMIRRORS)
        if anim is not None and frame.surface is not None:
            anim.write(frame.time, *frame.surface)
        step = frame.step if frame.step is not None else round(frame.time / dt)
        if bar is not None:
            bar.update(frame.time, step)
        elif callable(progress):
            progress(frame.time, step)

    t0 = _time.perf_counter()
    n_steps, stats, error = -1, {}, None
    try:
        summary = run_scenario(sc, on_output=on_output, should_stop=should_stop, newton=newton,
                               model=model)
        status, message, n_steps = summary.status, summary.message, summary.n_steps
        stats = getattr(summary, "stats", {})
        extras.finish(summary)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by Ctrl-C"
    except Exception as exc:              # a bug: keep the results, record why, then raise
        status, message, error = "failed", f"{type(exc).__name__}: {exc}", exc
        if folder is not None:
            (folder / "traceback.txt").write_text(traceback.format_exc())
    wall = _time.perf_counter() - t0
    writer.set_attrs(wall_time=wall, n_steps=n_steps, n_newton=int(stats.get("n_newton", -1)),
                     n_factorizations=int(stats.get("n_factorizations", -1)),
                     linear_solver=str(stats.get("linear_solver", "")))
    frames = writer.dataset()
    writer.set_attrs(**{f"summary_{k}": v for k, v in summarize(frames).items()})
    set_phase_step_attr(writer, frames)
    writer.close(status, message)
    if anim is not None:
        if extras.deployed_modes is not None and anim.quads is not None:
            from ..io.vtk import write_modes
            st = extras.deployed_modes
            write_modes(folder / "vtu" / "modes.vtu", st.points, anim.quads, anim.submirror,
                        st.node_shapes, st.frequency)
        anim.close()
    if bar is not None:
        bar.close()
    ds = writer.dataset()
    if folder is not None and plots and sc.output.plots and writer.n_frames:
        from ..plots import write_plots
        (folder / "plots").mkdir(exist_ok=True)
        write_plots(ds, folder / "plots")
    if error is not None:
        raise error
    return ds


class _Extras:
    """The results that are not time series: the surface maps at their times and the modal
    analyses, set on the writer as they come (so a killed run keeps them up to its last flush)."""

    def __init__(self, writer, pupil_samples: int):
        self.writer, self.pupil_samples = writer, int(pupil_samples)
        self.maps, self.modes = [], []
        self.deployed_modes = None

    def add(self, frame):
        smap, modes = getattr(frame, "surface_map", None), getattr(frame, "modes", None)
        if smap is not None:
            self.maps.append((frame.time, smap))
            self._write_maps()
        if modes is not None:
            self.modes.append(modes)
            if (modes.node_shapes is not None and "petal_deployed" in frame.values
                    and np.all(np.asarray(frame.values["petal_deployed"]) > 0.5)):
                self.deployed_modes = modes
            self._write_modes()

    def finish(self, summary):
        final = getattr(summary, "final_map", None)
        if final is not None:
            self.maps.append(final)
        if self.maps:
            self._write_maps()
        self.writer.set_attrs(zernike_condition=getattr(summary, "zernike_condition", float("nan")),
                              modal_wall_time=getattr(summary, "modal_seconds", 0.0))

    def _write_maps(self):
        from .optics import write_surface_maps
        write_surface_maps(self.writer, self.maps, self.pupil_samples)

    def _write_modes(self):
        from .modes import PARTS, VARIABLES as MODAL
        k = len(self.modes[0].frequency)
        data = {"frequency": np.stack([m.frequency for m in self.modes]),
                "modal_participation": np.stack([m.participation for m in self.modes]),
                "modes_opening_angle": np.stack([m.opening for m in self.modes])}
        coords = {"time_modes": ([m.time for m in self.modes], "s", "time of the modal analysis"),
                  "mode": (np.arange(1, k + 1), "1", "mode number, ascending frequency"),
                  "part": (np.array(PARTS, dtype=object), "1", "sub-mirror, or the rigid parts together")}
        for name, (dims, unit, long_name) in MODAL.items():
            self.writer.set_static(name, dims, data[name], unit, long_name,
                                   coords={d: coords[d] for d in dims if d in coords})


def summarize(ds) -> dict:
    """The key figures of a run (SI): peak pointing deviation [rad], peak |Q0| and |JQ0|
    deformation [m] (with the petal), peak sub-mirror surface RMS [m] (with the sub-mirror), the
    time each petal reached its deployed angle [s] (NaN if it did not); once the aperture is
    deployed, the peak and final wavefront RMS [m] and the final Strehl ratio; with modes, the
    lowest elastic frequency [Hz] of the last analysis."""
    out = {}
    if ds.sizes.get("time", 0) == 0:
        return out

    def peak(name):
        if name not in ds.data_vars or not np.isfinite(ds[name].values).any():
            return np.nan, ""
        da = ds[name]
        a = np.abs(np.nan_to_num(da.values, nan=0.0))
        idx = np.unravel_index(np.argmax(a), a.shape)
        label = str(da[da.dims[1]].values[idx[1]]) if da.ndim > 1 else ""
        return float(a[idx]), label

    out["pointing_deviation"], _ = peak("pointing_deviation")
    out["q0_deformation"], out["q0_petal"] = peak("q0_deformation")
    out["jq0_deformation"], out["jq0_petal"] = peak("jq0_deformation")
    out["surface_rms"], out["surface_rms_submirror"] = peak("surface_rms")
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
        f = np.asarray(ds["frequency"].values, float)[-1]
        f = f[np.isfinite(f)]
        n_rigid = int(ds.attrs.get("rigid_body_modes", 0))     # free-floating: the six lowest
        elastic = np.sort(f[np.argsort(np.abs(f))[n_rigid:]])
        out["modes_time"] = float(ds["time_modes"].values[-1])
        out["frequency_lowest"] = float(elastic.min()) if elastic.size else np.nan
    if "petal_deployed" in ds.data_vars and "opening_angle" in ds.data_vars:
        dep = np.asarray(ds["petal_deployed"].values) > 0.5
        t = np.asarray(ds["time"].values)
        moved = np.abs(np.asarray(ds["opening_angle"].values)).max(axis=0) > 0.0
        out["deploy_times"] = np.array([t[np.argmax(dep[:, k])] if dep[:, k].any() and moved[k] else np.nan
                                        for k in range(dep.shape[1])])
    return out


def format_summary(ds) -> list[str]:
    """The run summary as a few lines (display units: arcsec, mm or um, s)."""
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
