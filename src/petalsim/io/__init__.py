"""Files petalsim writes: ``results.nc`` (NetCDF4, incremental), output folders, TOML.

Workflow::

    from petalsim.io import ResultsWriter
    w = ResultsWriter("out/results.nc", {"hinge_angle": (("petal",), "rad", "...")}, attrs={...})
    w.append(0.0, {"hinge_angle": angles})        # as the run goes; the file stays readable
    w.close("completed", "reached t_end")

The telescope's ParaView animation is :class:`petalsim.fdst.animation.MirrorAnimation`.
"""
from __future__ import annotations

__all__ = ["ResultsWriter", "open_results"]


def __getattr__(name):          # xarray is imported only when used
    if name in ("ResultsWriter", "open_results"):
        from . import netcdf
        return getattr(netcdf, name)
    raise AttributeError(f"module 'petalsim.io' has no attribute {name!r}")
