"""petalsim: deployment dynamics of flexible segmented space-telescope mirrors.

The flat public API; see the README for a walk-through. The names are loaded on first use
(PEP 562), so that ``import petalsim.X`` costs only what X itself imports.
"""
from __future__ import annotations

import importlib

from ._version import __version__

#: public name -> (module, attribute in it; None: the module itself)
_PUBLIC = {
    "mesh": (".mesh", None), "units": (".units", None), "materials": (".materials", None),
    "ConvergenceError": (".errors", "ConvergenceError"), "InputError": (".errors", "InputError"),
    "ShellMesh": (".mesh", "ShellMesh"),
    "Laminate": (".laminate", "Laminate"),
    "KirchhoffShell": (".elements.kirchhoff", "KirchhoffShell"),
    "ShellModel": (".shell_model", "ShellModel"),
    "StaticResult": (".statics", "StaticResult"),
    "System": (".mbs.system", "System"),
    "Results": (".mbs.results", "Results"),
    "NewtonOptions": (".solvers.options", "NewtonOptions"),
    "Status": (".solvers.status", "Status"),
    "Scenario": (".fdst.scenario", "Scenario"), "load_scenario": (".fdst.scenario", "load_scenario"),
    "PRESETS": (".fdst.presets", "PRESETS"), "fast": (".fdst.presets", "fast"),
    "get_preset": (".fdst.presets", "get_preset"),
    "run": (".fdst.run", "run"),
    "modes": (".fdst.modes", "modes"),
    "open_results": (".io.netcdf", "open_results"),
    "plot": (".fdst.plots", "plot"),
    "sweep": (".fdst.sweep", "sweep"),
    "paper": (".report.paper", "paper"),
}

__all__ = ["__version__", *_PUBLIC]


def __getattr__(name):
    if name not in _PUBLIC:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module, attribute = _PUBLIC[name]
    value = importlib.import_module(module, __name__)
    if attribute is not None:
        value = getattr(value, attribute)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))
