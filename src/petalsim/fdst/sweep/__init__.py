"""Parameter sweeps: many F-DST runs over the product of axes, on Dask.

A sweep file (TOML)::

    base = "elastic-hinge"            # a preset name, or a scenario file (relative to this file)
    metrics = ["q0_deformation_peak", "settling_time"]     # optional; default: DEFAULT_METRICS
    rank = "q0_deformation_peak"      # optional: the metric the table of best points sorts by
    [set]                             # applied to every point
    "simulation.t_end" = "2 s"
    [axes]                            # one dimension each; the points are their product
    "elastic.stiffness" = [20.0, 30.0, 40.0]                # explicit values
    "elastic.damping" = {start = 15.0, stop = 25.0, num = 3}   # evenly spaced, both ends included
    [random]                          # optional: a "sample" dimension of n seeded random draws
    n = 8
    seed = 1
    "petals.A1.fold_angle" = {normal = ["85 deg", "0.5 deg"]}  # mean, standard deviation
    "elastic.release_time" = {uniform = ["4 ms", "6 ms"]}      # low, high

Keys are the scenario's dotted field names (``petalsim schema``); values are as in a scenario
file (a plain number in the field's display unit, or a string with its unit); an axis or a
random field overrides the same field in ``[set]``. Every point is
``base`` updated with ``[set]``, one value of each axis (and one draw of each random field), and
is validated as a :class:`~petalsim.fdst.scenario.Scenario` before anything runs:

* a bad sweep file (unknown key or field, a value that is invalid on its own, i.e. applied alone
  to ``base`` + ``[set]``, an empty axis, an unknown metric) is an :class:`InputError` naming the
  field, and nothing is written;
* a combination of valid values that the scenario refuses (a cross-field check, e.g.
  ``simulation.dt`` > ``simulation.t_end``), and a random draw outside its field's range, is a
  *failed point* (status ``failed``, the error recorded); so is a run whose model cannot be
  built, whose Newton iteration fails, or that does not reach ``t_end``. A failed point never
  stops the sweep.

Each point runs ``petalsim.run(scenario, DIR/runs/<id>/, vtu=False, plots=False)`` on a Dask
worker; ``<id>`` is the sha256 of the point scenario's TOML. A finished point leaves
``results.nc`` (status completed) and ``point.json`` (its metrics) there and is skipped when the
sweep is run again, so a killed sweep resumes where it stopped; failed points are tried again.
The workers must see ``DIR`` (the same file system as the caller).

The sweep writes ``DIR/sweep.nc`` (the axes as dimensions with their values in display units,
one variable per metric in SI units, ``status``, ``error`` and ``point_id`` per point),
``DIR/sweep.toml`` (the sweep file as given) and ``DIR/plots/<metric>.png`` (a line plot over
one axis, a heat map over two; none for more).

Metrics (:data:`METRICS`; SI units; "peak" is the maximum of the absolute value over the
outputs of the run, and over petals or sub-mirrors where the variable has them):

========================== ====== ========================================================
pointing_deviation_peak    rad    peak angle of the optical axis from its initial direction
q0_deformation_peak        m      peak elastic deformation of Q0 (petal rim midpoint)
jq0_deformation_peak       m      peak elastic deformation of JQ0 (center mirror edge midpoint)
surface_rms_peak           m      peak surface RMS of any sub-mirror
surface_rms_final          m      largest sub-mirror surface RMS at the last output
surface_rms_total_final    m      aperture surface RMS at the last output (NaN: not deployed)
settling_time              s      per petal (dimension ``petal``): the first output time after
                                  which the hinge stays settled to the end of the run, i.e.
                                  ``|opening_rate|`` <= 2% of its peak and the opening angle
                                  within 1% of its total travel from its final value; NaN for a
                                  hinge that does not move (travel <= 1e-6 rad) or has not
                                  settled at the last output
hinge_torque_peak          N m    peak drive torque of any hinge
satellite_displacement_peak m     peak magnitude of the satellite body's displacement
deploy_time                s      per petal: first time a petal that moves is at its deployed
                                  angle (definitions: :mod:`petalsim.fdst.summary`)
========================== ====== ========================================================
"""
from ..summary import DEFAULT_METRICS, METRICS, compute_metrics, settling_times
from .output import best_points, write_plots
from .runner import run_point, sweep
from .spec import Point, SweepSpec, load_sweep

__all__ = ["sweep", "load_sweep", "SweepSpec", "Point", "compute_metrics", "settling_times",
           "DEFAULT_METRICS", "METRICS", "best_points", "write_plots", "run_point"]
