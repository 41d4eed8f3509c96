"""petalsim: deployment dynamics of flexible segmented space-telescope mirrors.

The flat public API; see the README for a walk-through.
"""
from __future__ import annotations

__version__ = "0.1.0"

from . import mesh, units
from .errors import ConvergenceError, InputError
from .mesh import ShellMesh
from . import materials
from .laminate import Laminate
from .elements import KirchhoffShell
from .shell_model import ShellModel
from .statics import StaticResult
from .mbs import System
from .mbs.results import Results
from .solvers import NewtonOptions, Status
from .fdst.scenario import Scenario, load_scenario
from .fdst.presets import PRESETS, fast, get_preset
from .fdst.run import run
from .fdst.modes import modes
from .fdst.opd_export import export_opd, opd_map
from .io.netcdf import open_results
from .plots import plot
from .sweep import sweep
from .report import paper
