"""Built-in scenarios: the paper's simulations (see ``docs/model.md``) and a quick default.

Workflow::

    from petalsim.fdst.presets import PRESETS, get_preset
    for p in PRESETS.values():
        print(p.name, p.description)
    sc = get_preset("servo")                      # a validated petalsim.Scenario

Each preset is a small TOML-like dict of what differs from the schema defaults (which are the
paper's telescope), so ``petalsim run --preset NAME --save-scenario FILE`` writes the complete
scenario. The names are part of the public interface: scripts rely on them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import InputError
from .names import PETALS
from .scenario import Scenario

__all__ = ["Preset", "PRESETS", "get_preset", "preset_names"]


@dataclass(frozen=True)
class Preset:
    """A named scenario: ``name``, a one-line ``description`` and the overrides ``data``."""
    name: str
    description: str
    data: dict = field(hash=False, compare=False)

    def scenario(self) -> Scenario:
        """The validated scenario (name and description filled in)."""
        return Scenario.from_dict({"name": self.name, "description": self.description, **self.data})


def _deploy(names, drive):
    return {n: {"drive": drive} for n in names}


_PRESETS = (
    Preset("default", "A1 unfolds by servo in 3 s on a fixed center, 4 s simulated at dt 2 ms "
           "(a first run: shorter than the paper's, on the same converged mesh)",
           {"support": "center-fixed", "petals": _deploy(["A1"], "servo"),
            "servo": {"law": "cycloidal", "duration": 3.0},
            "simulation": {"t_end": 4.0, "dt": 2e-3}, "output": {"every": 10, "vtu_every": 2}}),
    Preset("elastic-hinge", "A1 deploys by its elastic hinge (K = 30 N mm/deg, c = 25 N mm s/deg, "
           "latch) on a fixed center, 10 s (paper Figs. 11-15)",
           {"support": "center-fixed", "petals": _deploy(["A1"], "elastic"),
            "simulation": {"t_end": 10.0}}),
    Preset("servo", "A1 deploys by servo (cycloidal, 15 deg/s mean over 85 deg) on a fixed "
           "center, 10 s (paper Figs. 11-15)",
           {"support": "center-fixed", "petals": _deploy(["A1"], "servo"),
            "simulation": {"t_end": 10.0}}),
    Preset("strategy-a1", "free-floating satellite, A1 alone deploys by servo, 10 s "
           "(paper Figs. 16-23)",
           {"support": "free-floating", "petals": _deploy(["A1"], "servo"),
            "simulation": {"t_end": 10.0}}),
    Preset("strategy-a1a5", "free-floating satellite, A1 + A5 deploy together by servo, 10 s "
           "(paper Figs. 16-23)",
           {"support": "free-floating", "petals": _deploy(["A1", "A5"], "servo"),
            "simulation": {"t_end": 10.0}}),
    Preset("strategy-a1a3a5a7", "free-floating satellite, A1 + A3 + A5 + A7 deploy together by "
           "servo, 10 s (paper Figs. 16-23)",
           {"support": "free-floating", "petals": _deploy(["A1", "A3", "A5", "A7"], "servo"),
            "simulation": {"t_end": 10.0}}),
    Preset("method-comparison", "A1 deploys by its elastic hinge on a fixed center, 4 s: the scenario of "
           "the paper's method comparison (Fig. 10; run it with petals.A1.method = ancf-shell, "
           "ancf-plate and hcm: petalsim.fdst.methods.compare)",
           {"support": "center-fixed", "petals": _deploy(["A1"], "elastic"),
            "simulation": {"t_end": 4.0}}),
    Preset("all-petals", "free-floating satellite, all eight petals deploy together by servo, 10 s",
           {"support": "free-floating", "petals": _deploy(PETALS, "servo"),
            "simulation": {"t_end": 10.0}}),
)

#: name -> :class:`Preset`, in display order
PRESETS: dict[str, Preset] = {p.name: p for p in _PRESETS}


def preset_names() -> tuple[str, ...]:
    return tuple(PRESETS)


def get_preset(name: str) -> Scenario:
    """The validated scenario of preset ``name``; InputError naming the presets if unknown."""
    if name not in PRESETS:
        raise InputError(f"preset: no preset {name!r}; the presets are {', '.join(PRESETS)} "
                         "(petalsim presets)")
    return PRESETS[name].scenario()


#: the local error tolerance of :func:`fast` (relative, per step): on the all-petals and
#: elastic-hinge presets the peak Q0 stays within 0.8% of the fixed 1 ms ANCF run; a looser
#: tolerance lets the steps outgrow the output interval and the peak Q0 leave the 1% band
#: (benchmarks/README.md)
FAST_TOLERANCE = 2e-6


def fast_overrides() -> dict:
    """The fields :func:`fast` sets."""
    from .names import PETALS
    return {"center": {"method": "hcm"}, "petals": {n: {"method": "hcm"} for n in PETALS},
            "simulation": {"step_control": "adaptive", "tolerance": FAST_TOLERANCE}}


def fast(scenario: Scenario) -> Scenario:
    """The scenario's fast variant, for sweeps: every sub-mirror by hybrid coordinates (its
    ``hcm.n_modes`` fixed-interface modes of the scenario's own mesh, plus the interfaces'
    constraint modes) and error-controlled steps at tolerance :data:`FAST_TOLERANCE`. On the
    all-petals and elastic-hinge presets it runs about as fast as real time or faster, with the
    peak Q0 within 1% of the fixed-step ANCF run (``benchmarks/README.md``); its limit is the
    modal bodies' linearity (docs/model.md)."""
    return scenario.updated(fast_overrides())
