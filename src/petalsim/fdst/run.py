"""Run an F-DST scenario and write its files: :func:`run` (``petalsim.run``).

It takes a :class:`~petalsim.fdst.scenario.Scenario`, a TOML file or a preset name, returns the
results as an :class:`xarray.Dataset` and, given ``out``, writes exactly what ``petalsim run``
writes::

    out/results.nc          time series (written as the run goes; status, stop_reason)
    out/scenario.toml       the complete scenario
    out/plots/*.png         one plot per quantity group
    out/vtu/mirror.pvd      ParaView animation (+ out/vtu/mirror_XXXX.vtu frames)

The inputs are checked by :mod:`petalsim.fdst.inputs`, the integration streams from
:func:`petalsim.fdst.stream.run_scenario`, the summary is :mod:`petalsim.fdst.summary`'s.
"""
from __future__ import annotations

import time as _time
import traceback
import warnings

import numpy as np

from .._version import __version__
from ..io.folders import prepare_output
from ..io.netcdf import ResultsWriter
from ..optics import PupilGrid, zernike_name
from ..progress import ProgressBar
from ..solvers import NewtonOptions
from .animation import MirrorAnimation, write_modes
from .inputs import build_checked, resolve_scenario
from .metrics import VARIABLES
from .modes import PARTS, VARIABLES as MODAL
from .names import PETALS, SUBMIRRORS
from .plots import write_plots
from .stream import run_scenario
from .summary import summarize

#: what a run writes into its output folder (``force`` replaces these, nothing else)
OUTPUTS = ("results.nc", "results.nc.tmp", "scenario.toml", "traceback.txt", "plots", "vtu", "modes.nc",
           "modes.vtu")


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
    the scenario as TOML, and the run summary (``summary_*``, see :func:`petalsim.fdst.summary.summarize`). A failed
    run returns (and writes) what it computed; an unexpected error writes ``traceback.txt`` and
    is raised after the results are closed.
    """
    sc = resolve_scenario(scenario, t_end)
    if not sc.deploying:
        warnings.warn(f"scenario {sc.name!r}: no petal deploys (every drive is 'hold'); the run only "
                      "holds the folded mirror", stacklevel=2)
    model = build_checked(sc)                 # refused before anything is written
    folder = prepare_output(out, OUTPUTS, force) if out is not None else None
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
    extras = _Extras(writer, sc.geometry.aperture_radius)
    anim = None
    if folder is not None and vtu and sc.output.vtu_every > 0:
        (folder / "vtu").mkdir()
        anim = MirrorAnimation(folder / "vtu")
    bar = None
    if progress is True:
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
        stats = summary.stats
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
    writer.set_attrs(**{f"summary_{k}": v for k, v in summarize(writer.dataset()).items()})
    writer.close(status, message)
    if anim is not None:
        if extras.deployed_modes is not None and anim.quads is not None:
            st = extras.deployed_modes
            write_modes(folder / "vtu" / "modes.vtu", st.points, anim.quads, anim.submirror,
                        st.node_shapes, st.frequency)
        anim.close()
    if bar is not None:
        bar.close()
    ds = writer.dataset()
    if folder is not None and plots and sc.output.plots and writer.n_frames:
        (folder / "plots").mkdir(exist_ok=True)
        write_plots(ds, folder / "plots")
    if error is not None:
        raise error
    return ds


class _Extras:
    """The results that are not time series: the surface maps at their times and the modal
    analyses, set on the writer as they come (so a killed run keeps them up to its last flush)."""

    def __init__(self, writer, radius: float):
        self.writer, self.radius = writer, float(radius)
        self.maps, self.modes = [], []
        self.deployed_modes = None

    def add(self, frame):
        smap, modes = frame.surface_map, frame.modes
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
        final = summary.final_map
        if final is not None:
            self.maps.append(final)
        if self.maps:
            self._write_maps()
        self.writer.set_attrs(zernike_condition=summary.zernike_condition,
                              modal_wall_time=summary.modal_seconds)

    def _write_maps(self):
        n = self.maps[0][1].shape[0]
        x = PupilGrid.centres(self.radius, n)
        self.writer.set_static(
            "surface_error_map", ("map_time", "pupil_y", "pupil_x"), np.stack([m for _, m in self.maps]),
            "m", "surface error normal to the ideal paraboloid on the pupil grid (NaN outside the aperture)",
            coords={"map_time": ([t for t, _ in self.maps], "s", "time of the map"),
                    "pupil_x": (x, "m", "pixel centre x in the ideal mirror's frame"),
                    "pupil_y": (x, "m", "pixel centre y in the ideal mirror's frame")})

    def _write_modes(self):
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
