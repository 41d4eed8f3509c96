"""The scales of a compiled model: its length ``L``, which coordinates and constraint rows are
lengths, a typical mass, and the weights of Newton's increments.

``L`` is the model's extent about its centre (rigid bodies' positions, shell nodes, joint
points), at least every rigid body's radius of gyration and 1 mm. Lengths are divided by ``L``
in the integrator's norms, so that positions and dimensionless coordinates (Euler parameters,
slopes) weigh alike.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ModelScales:
    """``L`` [m]; ``is_length (n,)`` coordinates in metres; ``coordinate_scale (n,)`` (``L`` on
    lengths, 1 elsewhere); ``newton_scale (n,)`` (:func:`newton_scale`); ``length_rows (m,)``
    constraint equations in metres; ``constraint_scale (m,)``; ``mass_scale`` [kg] the median
    positive diagonal entry of the mass matrix."""
    L: float
    is_length: np.ndarray
    coordinate_scale: np.ndarray
    newton_scale: np.ndarray
    length_rows: np.ndarray
    constraint_scale: np.ndarray
    mass_scale: float


def model_scales(n, points, group, shells, constraints, q0) -> ModelScales:
    """The scales of a model of ``n`` coordinates at its initial state ``q0``: ``points`` the
    joints' points, ``group`` the :class:`~petalsim.mbs.bodies.RigidGroup` (or None), ``shells``
    the :class:`~petalsim.mbs.shell_group.ShellBlock` list, ``constraints`` in row order."""
    is_len = np.zeros(n, dtype=bool)
    pts = [np.zeros((0, 3))] + [np.asarray(P, float).reshape(-1, 3) for P in points]
    radii = [0.0]
    if group is not None:
        is_len[group.ir.ravel()] = True
        pts.append(q0[group.ir])
        radii += list(np.sqrt(np.trace(group.J, axis1=1, axis2=2) / group.mass))
    for sh in shells:
        idx = sh.body.offset + sh.body.position_dofs
        is_len[idx.ravel()] = True
        pts.append(q0[idx])
    X = np.vstack(pts)
    ext = float(np.linalg.norm(X - X.mean(axis=0), axis=1).max()) if len(X) else 0.0
    L = max(1e-3, ext, max(radii))
    coordinate_scale = np.where(is_len, L, 1.0)
    lr = np.concatenate([c.length_rows for c in constraints]) if constraints else np.zeros(0, bool)
    length_rows = lr.astype(bool)
    return ModelScales(L, is_len, coordinate_scale, newton_scale(coordinate_scale, shells, L), length_rows,
                       np.where(length_rows, L, 1.0), _mass_scale(group, shells, q0))


def _mass_scale(group, shells, q0) -> float:
    diag = []
    if group is not None:
        mb = group.mass_blocks(q0)
        diag.append(np.diagonal(mb, axis1=1, axis2=2).ravel())
    for sh in shells:
        diag.append(sh.M.diagonal())
    d = np.concatenate(diag) if diag else np.ones(1)
    d = d[d > 0]
    return float(np.median(d)) if d.size else 1.0


def newton_scale(coordinate_scale, shells, L) -> np.ndarray:
    """Newton's increment scales: ``coordinate_scale``, but an ANCF shell's nodal slopes at
    ``L / l`` (``l`` the chart size of the largest element at the node): a slope increment ``ds``
    moves the element's points by at most ``~0.15 l ds`` (cubic Hermite), so the slopes are held
    to the accuracy the positions have, and no tighter. At unit scale a free corner's slopes,
    which carry the shells' unresolved high-frequency response, keep Newton iterating after every
    position has converged."""
    scale = coordinate_scale.copy()
    for sh in shells:
        body = sh.body
        mesh = getattr(body.element, "mesh", None)
        n_nodes = body.position_dofs.shape[0]
        per_node = body.n // max(1, n_nodes)
        if (mesh is None or per_node * n_nodes != body.n or per_node <= 3 or not np.array_equal(
                body.position_dofs, per_node * np.arange(n_nodes)[:, None] + np.arange(3))):
            continue
        size = np.sqrt(np.abs(mesh.chart_areas()))
        le = np.zeros(n_nodes)
        np.maximum.at(le, mesh.quads.ravel(), np.repeat(size, mesh.quads.shape[1]))
        le = np.where(le > 0, le, L)
        slopes = (body.offset + per_node * np.arange(n_nodes)[:, None] + np.arange(3, per_node)).ravel()
        scale[slopes] = np.maximum(1.0, np.repeat(L / le, per_node - 3))
    return scale
