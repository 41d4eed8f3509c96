"""Nested refinement of the telescope's meshes: the same mesh with every step split in ``k``.

Every ``mesh.*`` count is multiplied by ``k``; the gradings (``center_grading``,
``petal_grading``, ``hinge_grading``) describe the lines, not the counts
(:func:`petalsim.mesh.graded`, :func:`petalsim.fdst.mesh.hinge_edge_fractions`), so they are kept
and every node of the coarser mesh is a node of the finer one (bit for bit). Three such meshes
(``k`` = 1, 2, 4) give the observed order and the Richardson estimate of a quantity
(:func:`petalsim.verify.convergence.richardson`).
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError

__all__ = ["refine", "MESH_COUNTS"]

#: the mesh fields that count steps (multiplied by the refinement factor)
MESH_COUNTS = ("center_n", "center_n_radial", "petal_n_radial", "petal_n_circ")


def refine(scenario, k: int):
    """``scenario`` with its shell meshes refined ``k`` times in every direction (nested).

    Parameters
    ----------
    scenario : :class:`petalsim.fdst.scenario.Scenario`
    k : refinement factor, a whole number 1..8 (1 returns the scenario unchanged)

    Raises
    ------
    InputError
        ``k`` out of range or not a whole number.
    """
    if (isinstance(k, bool) or not isinstance(k, (int, float, np.integer, np.floating))
            or not float(k).is_integer() or not 1 <= int(k) <= 8):
        raise InputError(f"refine: must be a whole number in 1..8, got {k!r}")
    k = int(k)
    if k == 1:
        return scenario
    m = scenario.mesh
    return scenario.updated({"mesh": {name: getattr(m, name) * k for name in MESH_COUNTS}})
