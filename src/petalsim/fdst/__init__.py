"""The flower-like deployable space telescope (F-DST): presets, model, metrics, runs and sweeps.

Workflow::

    from petalsim.fdst import PRESETS, get_preset, run_scenario
    sc = get_preset("servo")                         # or petalsim.load_scenario(path)
    summary = run_scenario(sc, on_output=print, should_stop=lambda: False)

Only the presets are imported eagerly; everything else is loaded on first use, so that
``petalsim presets`` and scenario validation stay fast.
"""
from __future__ import annotations

from .presets import PRESETS, Preset, get_preset, preset_names

_LAZY = {  # name -> submodule that defines it
    "run_scenario": "stream", "RunSummary": "stream", "Frame": "stream",
    "summarize": "summary", "format_summary": "summary",
    "VARIABLES": "metrics", "MirrorGeometry": "geometry", "modes": "modes", "ModalAnalysis": "modes",
    "refine": "refine",
}


def __getattr__(name):
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
