"""Natural modes of the F-DST telescope: along a run, or at a chosen opening without one.

The system is linearized as :mod:`petalsim.mbs.modes` states, with the drives as they act: a
servo (and a held petal) locks its hinge, an elastic hinge adds its spring, a latched hinge is
locked. During a run (``modes.every`` > 0) the state is the run's own (positions, velocities,
accelerations and multipliers: the geometric stiffness of the deployment's inertial loads
included); :func:`modes_at_opening` takes the stress-free mirror at an opening angle at rest
(multipliers zero), the quick look of ``petalsim modes``.

Participation: each mode's kinetic-energy share in each sub-mirror (C, A1..A8) and in the rigid
parts together (hinge brackets, and the spacecraft when free-floating), summing to 1.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..io.folders import prepare_output
from ..mbs.modes import natural_modes
from ..mbs.rotation import quaternion_from_matrix, rotation_matrix
from .animation import write_modes
from .inputs import build_checked, resolve_scenario
from .names import PETALS, SUBMIRRORS
from .observer import FdstObserver, mesh_cells, submirror_meshes

#: the parts a mode's kinetic energy is shared over
PARTS = SUBMIRRORS + ("rigid",)

#: what :func:`modes` writes into its output folder (``force`` replaces these, nothing else)
MODES_OUTPUTS = ("modes.nc", "modes.vtu")

#: what the modal analysis adds to results.nc (dimension ``time_modes`` instead of ``time``)
VARIABLES = {
    "frequency": (("time_modes", "mode"), "Hz", "natural frequencies of the constrained system linearized about the state at time_modes"),
    "modal_participation": (("time_modes", "mode", "part"), "1", "kinetic-energy share of each mode in each sub-mirror and in the rigid parts"),
    "modes_opening_angle": (("time_modes", "petal"), "rad", "opening angle of each petal at time_modes"),
}


@dataclass
class ModalState:
    """The modes at one state: ``time`` [s], ``opening (8,)`` [rad], ``frequency (k,)`` [Hz],
    ``participation (k, 10)`` over :data:`PARTS`, and ``node_shapes (k, n_nodes, 3)``: the mode
    shapes at the shell nodes (nodal position components, C then A1..A8), mass normalized."""

    time: float
    opening: np.ndarray
    frequency: np.ndarray
    participation: np.ndarray
    node_shapes: np.ndarray
    points: np.ndarray          # current node positions (n_nodes, 3) [m]


class ModalAnalysis:
    """Modes of an :class:`~petalsim.fdst.model.FdstModel` about given states."""

    def __init__(self, model, problem, observer=None):
        self.model, self.problem = model, problem
        # the sub-mirrors' (equivalent) ANCF coordinates: a run's own observer, or a new one
        self.obs = FdstObserver(model) if observer is None else observer

    def _sub_mirror(self, i, q, shapes):
        """Node positions ``(n_nodes, 3)``, nodal mode shapes ``(n_nodes, 3, k)`` and kinetic
        energies ``(k,)`` of the modes in sub-mirror ``i``."""
        obs = self.obs
        sl = obs.slices[i]
        if i not in obs.hybrid:
            phi = shapes[sl]
            energy = np.einsum("ik,ik->k", phi, self._mass[sl, sl] @ phi)
            return q[sl].reshape(-1, 3, 3)[:, 0], phi.reshape(-1, 3, 3, phi.shape[1])[:, 0], energy
        b = obs.hybrid[i][0]
        g = b.gdofs
        phi = shapes[g]
        energy = np.einsum("ik,ik->k", phi, b.mass_matrix(q[g]) @ phi)
        # equivalent ANCF shapes: central differences of the map to ANCF coordinates
        e = obs.coords(q, i)
        h = 1e-6 * max(1.0, float(np.abs(q[g]).max()))
        dq = np.zeros((len(q), phi.shape[1]))
        dq[g] = phi
        d = np.stack([(obs.coords(q + h * dq[:, k], i) - obs.coords(q - h * dq[:, k], i)) / (2 * h)
                      for k in range(phi.shape[1])], axis=1)
        return e.reshape(-1, 3, 3)[:, 0], d.reshape(-1, 3, 3, phi.shape[1])[:, 0], energy

    def __call__(self, t, q, v=None, a=None, lam=None, count: int = 12, opening=None) -> ModalState:
        md = natural_modes(self.problem, q, count, t=t, v=v, a=a, lam=lam)
        self._mass = md.mass
        parts = [self._sub_mirror(i, q, md.shapes) for i in range(9)]
        shells = np.column_stack([p[2] for p in parts])
        part = np.column_stack([shells, np.clip(1.0 - shells.sum(axis=1), 0.0, None)])
        shapes = np.concatenate([p[1] for p in parts])           # (n_nodes, 3, k)
        points = np.vstack([p[0] for p in parts])
        return ModalState(float(t), None if opening is None else np.asarray(opening, float),
                          md.frequency, part, np.moveaxis(shapes, 2, 0), points)


def configuration(model, problem, opening) -> np.ndarray:
    """Coordinates with petal ``k`` (and its bracket) turned rigidly about its hinge to the
    opening angle ``opening[k]`` [rad] (0 folded, its fold angle deployed), from the model's
    folded start; the center mirror and the rest as built."""
    q = problem.q0.copy()
    geo, sysm = model.geometry, model.system
    for k in range(8):
        fwd, fold = bool(model.forward[k]), float(model.fold_angles[k])
        Rf, tf = geo.fold_transform(k, fwd, fold)
        Rh, th = geo.fold_transform(k, fwd, fold - float(opening[k]))
        T = Rh @ Rf.T
        d = th - T @ tf
        if model.petals[k].kind != "hybrid":    # a hybrid-coordinate petal moves with its bracket
            sl = sysm.coordinate_slice(model.petals[k])
            c = q[sl].reshape(-1, 3) @ T.T
            c[0::3] += d
            q[sl] = c.ravel()
        bs = sysm.coordinate_slice(model.brackets[k])
        x = q[bs]
        q[bs] = np.concatenate([T @ x[:3] + d, quaternion_from_matrix(T @ rotation_matrix(x[3:7]))])
    return q


def modes_at_opening(model, opening=None, count: int = 12) -> ModalState:
    """Modes of the stress-free mirror at rest with the petals at ``opening (8,)`` [rad] (None:
    every petal deployed, its hinge locked), the drives as they act there: servo and held petals
    locked, elastic hinges on their spring (locked once deployed, if they latch)."""
    fold = np.asarray(model.fold_angles, float)
    deployed = opening is None
    opening = fold.copy() if deployed else np.asarray(opening, float)
    if opening.shape != (8,) or np.any(opening < 0.0) or np.any(opening > fold + 1e-12):
        raise InputError("opening: each petal's opening angle must lie in 0..its fold angle")
    problem, q = problem_at_opening(model, opening)
    return ModalAnalysis(model, problem)(STATIC_TIME, q, count=count, opening=opening)


#: the time at which a state "at rest" is linearized: any spring release ramp is complete
STATIC_TIME = 1e6


def problem_at_opening(model, opening):
    """A compiled problem and the coordinates of the stress-free mirror with the petals at
    ``opening (8,)`` [rad], the constraints switched as the drives act there: a petal out of its
    folded start no longer held, a latched petal locked at its deployed angle."""
    problem = model.system.compile()
    q = configuration(model, problem, opening)
    for f in problem.releases:
        problem.set_active(f.hold, abs(f.joint.angle(q[f.gdofs]).val[0] - f.joint.initial_angle) < 1e-9)
    for f in problem.latches:
        problem.set_active(f.lock, abs(f.joint.angle(q[f.gdofs]).val[0] - f.latch_at) < 1e-9)
    return problem, q


def modes(scenario, *, at_angle: float | None = None, deployed: bool = False, count: int | None = None,
          out=None, force: bool = False):
    """The modes of a scenario's telescope without a run (``petalsim modes``).

    ``at_angle`` [rad]: the deploying petals at this opening angle (0 folded, their fold angle
    deployed), the held petals folded; ``deployed``: every petal deployed (hinges locked);
    neither: the folded start. ``count``: modes (default ``modes.count``). Returns an
    :class:`xarray.Dataset` with ``frequency (mode)`` [Hz], ``modal_participation (mode, part)``
    and ``opening_angle (petal)``; with ``out`` (a folder) writes ``modes.nc`` and
    ``modes.vtu`` (the mode shapes as point data) there."""
    import xarray as xr

    sc = resolve_scenario(scenario)
    if at_angle is not None and deployed:
        raise InputError("at_angle / deployed: give one of them, not both")
    count = sc.modes.count if count is None else count
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError(f"count: must be a whole number >= 1, got {count!r}")
    model = build_checked(sc)
    fold = np.asarray(model.fold_angles, float)
    moving = np.array([sc.petals[n].drive != "hold" for n in PETALS])
    if at_angle is not None:
        a = float(at_angle)
        top = float(fold[moving].min()) if moving.any() else float(fold.min())
        if not 0.0 <= a <= top:
            raise InputError(f"at_angle: must be in 0..{np.degrees(top):g} deg (the deploying petals' "
                             f"fold angle), got {np.degrees(a):g} deg")
        opening = np.where(moving, a, 0.0)
    else:
        opening = None if deployed else np.zeros(8)
    folder = prepare_output(out, MODES_OUTPUTS, force) if out is not None else None
    st = modes_at_opening(model, opening, count)
    k = np.arange(1, len(st.frequency) + 1)
    ds = xr.Dataset(
        {"frequency": ("mode", st.frequency, {"units": "Hz", "long_name": VARIABLES["frequency"][2]}),
         "modal_participation": (("mode", "part"), st.participation,
                                 {"units": "1", "long_name": VARIABLES["modal_participation"][2]}),
         "opening_angle": ("petal", st.opening, {"units": "rad", "long_name": "opening angle of each petal"})},
        coords={"mode": k, "part": list(PARTS), "petal": list(PETALS)},
        attrs={"scenario": sc.to_toml(), "scenario_name": sc.name,
               "state": "deployed" if deployed else ("folded start" if at_angle is None else
                                                    f"opening {np.degrees(at_angle):g} deg"),
               "linearization": "stress-free mirror at rest; servo and held hinges locked, elastic "
                                "hinges on their spring, latched hinges locked"})
    if folder is not None:
        ds.to_netcdf(folder / "modes.nc", engine="h5netcdf")
        quads, ids = mesh_cells(submirror_meshes(model.geometry))
        write_modes(folder / "modes.vtu", st.points, quads, ids, st.node_shapes, st.frequency)
    return ds


def format_modes(ds, top: int = 3) -> list[str]:
    """The modes as table lines: number, frequency, the parts holding most of the kinetic energy."""
    lines = [f"{'mode':>4}  {'frequency':>12}  kinetic energy in"]
    parts = [str(p) for p in ds["part"].values]
    for i, f in enumerate(ds["frequency"].values):
        share = ds["modal_participation"].values[i]
        best = np.argsort(share)[::-1][:top]
        where = ", ".join(f"{parts[j]} {100 * share[j]:.0f}%" for j in best if share[j] >= 0.05)
        fs = f"{f:.4g} Hz" if abs(f) >= 1e-3 else "0 (rigid)"
        lines.append(f"{i + 1:>4}  {fs:>12}  {where}")
    return lines
