"""The deployed mirror's stiffness: hub clamped, every hinge locked, the stress-free mirror at rest.

What a structures engineer checks first, and what the residual vibration after a deployment
rings in: the lowest natural frequencies of the deployed telescope (center-fixed, the drives
locked, :func:`petalsim.fdst.modes.modes_at_opening`) and the static deflection along the
optical axis under a unit force at two points: Q0 (A1's rim midpoint) and JQ0 (the center
mirror's edge midpoint at A1's hinge). The deflection solves the linearized constrained problem

    [ K  G^T ] [ u      ]   [ f ]
    [ G  0   ] [ lambda ] = [ 0 ],    f = e_z at the node,

with ``K`` the tangent stiffness at the deployed stress-free state and ``G`` the Jacobian of the
hub clamp, the bracket bonds and the locked hinges (:func:`petalsim.mbs.modes.linearized_matrices`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..mbs.modes import linearized_matrices
from ..solvers.linalg import factorize

__all__ = ["DeployedStiffness", "deployed_stiffness"]


@dataclass(frozen=True)
class DeployedStiffness:
    """``frequency (count,)`` [Hz] of the deployed, center-fixed telescope; ``q0_deflection`` and
    ``jq0_deflection`` [m/N]: the z displacement of Q0 (A1's rim midpoint) and of JQ0 (C's edge
    midpoint at A1) under 1 N along z at that point; ``n_elements`` of the shell meshes."""

    frequency: np.ndarray
    q0_deflection: float
    jq0_deflection: float
    n_elements: int


def deployed_stiffness(scenario, count: int = 8) -> DeployedStiffness:
    """Frequencies and unit-force deflections of ``scenario``'s mirror deployed on a clamped hub
    (the scenario's support is replaced by ``center-fixed``; the drives lock the hinges)."""
    from .model import build_model
    from .modes import STATIC_TIME, modes_at_opening, problem_at_opening

    model = build_model(scenario.updated({"support": "center-fixed"}))
    freq = modes_at_opening(model, None, count).frequency
    problem, q = problem_at_opening(model, np.asarray(model.fold_angles, float))
    K, _, G = linearized_matrices(problem, STATIC_TIME, q)
    A = sp.bmat([[K, G.T], [G, None]], format="csc")
    fac = factorize(A)
    geo, system = model.geometry, model.system
    out = []
    for body, node in ((model.petals[0], geo.q0_node(0)), (model.center, geo.jq0_node(0))):
        dof = system.coordinate_slice(body).start + 9 * node + 2    # r_z of the node (r, r_u, r_v)
        rhs = np.zeros(A.shape[0])
        rhs[dof] = 1.0
        out.append(float(fac.solve(rhs)[dof]))
    n_el = sum(int(el.mesh.n_elements) for el in model.elements.values())
    return DeployedStiffness(np.asarray(freq, float), out[0], out[1], n_el)
