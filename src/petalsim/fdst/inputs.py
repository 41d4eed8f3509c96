"""A run's inputs: the scenario from what the caller gives, and the model it builds, both checked
before anything is written (an :class:`~petalsim.errors.InputError` of one line otherwise)."""
from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ..solvers.linalg import resolve_linear_solver
from .model import build_model
from .presets import PRESETS, get_preset
from .scenario import Scenario, load_scenario


def resolve_scenario(scenario, t_end=None) -> Scenario:
    """A validated :class:`Scenario` from a Scenario, a TOML path or a preset name (and an
    optional end time [s] that overrides ``simulation.t_end``)."""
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


def build_checked(sc: Scenario):
    """:func:`~petalsim.fdst.model.build_model`, with a model the scenario's numbers cannot build
    (e.g. a mesh element too distorted for the shell element) reported as an InputError naming
    the fields that shape the meshes; a linear solver that is not installed is reported first."""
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
