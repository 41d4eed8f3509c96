"""Reports: the paper reproduced (``petalsim paper``), written as Markdown and self-contained HTML.

* :mod:`~petalsim.report.paper`: the runs, the convergence and step checks, the assembly;
* :mod:`~petalsim.report.figures`: the paper's Figs. 10 to 23;
* :mod:`~petalsim.report.statements`: the paper's statements against petalsim's numbers, and the
  hand estimates beside them;
* :mod:`~petalsim.report.document`: blocks -> report.md + report.html.
"""
from .paper import paper

__all__ = ["paper"]
