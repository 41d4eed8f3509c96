"""The streaming core of a run: build the model, integrate, hand each output step to the caller.

:func:`run_scenario` integrates with the index-3 generalized-alpha scheme and calls
``on_output(frame)`` for every output step with the values of
:data:`petalsim.fdst.metrics.VARIABLES` (SI), in time order, the frames made in groups of
:data:`OUTPUT_BATCH` output states (and the last ones when the run ends). A run that fails
(Newton divergence) or is stopped returns what it computed and why. Writing files is
:func:`petalsim.fdst.run.run`'s.
"""
from __future__ import annotations

import dataclasses
import logging
import time as _time
from dataclasses import dataclass, field

import numpy as np

from ..solvers import GeneralizedAlpha, Integrator, NewtonOptions, Status, StepControl
from .inputs import build_checked
from .modes import ModalAnalysis, ModalState
from .names import PETALS
from .observer import FdstObserver

log = logging.getLogger(__name__)

#: output states whose frames are made together: their shells' strain energies and their
#: sub-mirrors' quadrature points and surface RMS are computed in one compiled call per thread
#: for the whole group (the mechanics, reactions and modes are taken from each state as it
#: comes); frames reach ``on_output`` in groups of this many, so a killed process loses up to
#: this many outputs
OUTPUT_BATCH = 16


@dataclass
class Frame:
    """One output step: ``time`` [s], ``step`` (steps taken), ``values`` (name -> array, SI),
    ``surface`` = (points, displacement, deformation) each (n, 3) [m] or None, on the first
    frame ``mesh_cells`` = (quads (n_q, 4), submirror id (n_q,): 0 = C, 1..8 = A1..A8), the
    aperture's ``surface_map`` (n, n) [m] on the pupil grid at a map time (``optics.map_times``)
    and the ``modes`` (a :class:`~petalsim.fdst.modes.ModalState`) at a modes time."""

    time: float
    step: int
    values: dict
    surface: tuple | None = None
    mesh_cells: tuple | None = None
    surface_map: np.ndarray | None = None      # (n, n) [m] at a map time (optics.map_times)
    modes: object | None = None                # a ModalState at a modes time (modes.every)


@dataclass
class RunSummary:
    """How a run ended (``status`` completed, failed or interrupted, and why), its step count,
    wall time [s] and output count, the last output's values, the integrator's statistics, the
    surface map of the last deployed output, the Zernike fit's condition number and the wall
    time [s] of the modal analyses."""

    status: str            # "completed", "failed" or "interrupted"
    message: str
    n_steps: int
    wall_time: float
    frames: int = 0
    final: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    final_map: tuple | None = None      # (time [s], map (n, n) [m]) of the last deployed output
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
        if obs.aperture_points is not None:
            last_deployed[0] = (float(st.t), obs.aperture_points)
            if map_times and st.t >= map_times[0] - 0.5 * sim.dt * out.every:
                while map_times and st.t >= map_times[0] - 0.5 * sim.dt * out.every:
                    map_times.pop(0)
                frame.surface_map = obs.optics.surface_map(obs.aperture_points)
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
        t_map, y = last_deployed[0]
        summary.final_map = (t_map, obs.optics.surface_map(y))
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
            return ModalState(float(st.t), np.asarray(opening, float), np.full(self.count, np.nan),
                              np.full((self.count, 10), np.nan), None, None)
        finally:
            self.seconds += _time.perf_counter() - t0
