"""Geometry of the F-DST primary mirror: meshes, hinge points, hinge axes and fold transforms.

The deployed mirror is the paraboloid ``z = (x^2 + y^2) / (4 f)`` with its vertex at the origin
and the optical axis along +z (the focus at ``(0, 0, f)``). The center octagon C has edge ``k``
centred on the polar angle ``45 k`` degrees; petal ``A_{k+1}`` is hinged to that edge. The center
mirror is meshed as an O-grid from the hub circle (``r = hub_radius``, where it is bonded to the
rigid hub at the shaft's end) to the octagon. The hinge is two points of the edge, nodes of both
the octagon and the petal meshes (at the fractions ``hinge_fractions`` of the edge length); its
axis is the chord through them, which is horizontal because the two points lie at equal radius.

Fold angle convention: each petal's hinge axis ``axis_k`` is oriented so that folding is a
*positive* rotation about it. Forward petals fold toward the focus (their rim moves to +z),
backward petals away from it. The hinge angle reported by petalsim is the fold angle still to
go: the fold angle at the start, 0 when deployed.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial.transform import Rotation

from .. import mesh as meshes
from . import mesh as fmesh
from ..errors import InputError



@dataclass(frozen=True)
class MirrorGeometry:
    """Deployed geometry of the F-DST mirror (SI units).

    Parameters
    ----------
    focal_length : f [m]
    aperture_radius : radius of the deployed mirror [m]
    center_circum_radius : circumradius of the center octagon [m]
    hub_radius : plan-view radius of the rigid hub bonded to the center mirror [m]
    n_center, n_center_radial, center_grading : center O-grid: subdivisions per octagon edge, from
        the hub to the edge, and the growth of the radial steps from the hub to the edge
        (:func:`petalsim.mesh.graded`)
    n_radial, n_circ, petal_grading : petal subdivisions from the hinge edge to the rim and along
        the hinge edge, and the growth of the radial steps from the hinge to the rim
    hinge_fractions : positions of the two hinge points along each edge (0..1)
    hinge_grading : growth of the steps along both sides of every hinge edge away from the hinge
        points (:func:`petalsim.fdst.mesh.hinge_edge_fractions`; 1 = equal steps)
    flat_petals : per petal, True for the paper's ANCF plate (:func:`petalsim.fdst.mesh.flat_petal`
        on the plane of its hinge line) instead of the paraboloidal shell
    """

    focal_length: float = 1.0
    aperture_radius: float = 0.5
    center_circum_radius: float = 0.175
    hub_radius: float = 0.03
    n_center: int = 4
    n_center_radial: int = 6
    center_grading: float = 1.3 ** 6
    n_radial: int = 6
    n_circ: int = 8
    petal_grading: float = 1.3 ** 6
    hinge_fractions: tuple[float, float] = (0.25, 0.75)
    hinge_grading: float = 1.0
    flat_petals: tuple[bool, ...] = (False,) * 8

    def __post_init__(self):
        if self.center_circum_radius * np.cos(np.pi / 8) >= self.aperture_radius:
            raise InputError("geometry.center_circumdiameter: the center octagon must lie inside the "
                             f"aperture (circumradius {self.center_circum_radius} m vs aperture radius "
                             f"{self.aperture_radius} m)")
        for f in self.hinge_fractions:
            for name, n in (("petal_n_circ", self.n_circ), ("center_n", self.n_center)):
                j = f * n
                if not (0 <= f <= 1) or abs(j - round(j)) > 1e-9:
                    raise InputError(f"geometry.hinge_fractions: {f} x mesh.{name} = {j} must be a node "
                                     f"index 0..{n} (use a multiple of 4 for 0.25/0.75)")

    # ------------------------------------------------------------------ meshes
    @cached_property
    def center_mesh(self) -> meshes.ShellMesh:
        return fmesh.paraboloid_octagon_ring(self.focal_length, self.center_circum_radius, self.hub_radius,
                                              self.n_center, self.n_center_radial, self.center_grading,
                                              self.edge_fractions(self.n_center))

    def edge_fractions(self, n: int) -> np.ndarray:
        """Positions ``(n + 1,)`` of the nodes along a hinge edge of ``n`` steps (fractions of
        the edge), refined toward the hinge points by ``hinge_grading``."""
        return fmesh.hinge_edge_fractions(n, self.hinge_fractions, self.hinge_grading)

    def petal_mesh(self, k: int) -> meshes.ShellMesh:
        return self._petal_meshes[k]

    @cached_property
    def _petal_meshes(self):
        out = []
        for k in range(8):
            args = (self.focal_length, self.center_circum_radius, self.aperture_radius, self.n_radial,
                    self.n_circ, k, self.petal_grading)
            frac = self.edge_fractions(self.n_circ)
            if self.flat_petals[k]:
                jc = [int(round(f * self.n_center)) for f in self.hinge_fractions]
                ends = self.center_mesh.node_sets[f"edge{k}"][jc]
                z_hinge = float(self.center_mesh.nodes[ends, 2].mean())   # both hinge points: same r
                out.append(fmesh.flat_petal(*args, height=z_hinge, edge_fractions=frac))
            else:
                out.append(fmesh.paraboloid_petal(*args, edge_fractions=frac))
        return tuple(out)

    @property
    def hub_nodes(self) -> np.ndarray:
        """Center-mirror nodes on the hub circle (bonded to the hub)."""
        return self.center_mesh.node_sets["hub"]

    def hub_disk(self, areal_density: float) -> tuple[float, float, np.ndarray]:
        """Mass [kg], centre-of-mass height [m] and inertia about that centre ``(3, 3)`` [kg m^2]
        of the mirror laminate inside the hub circle (it moves with the hub), by quadrature over
        the paraboloid ``z = r^2/(4f)`` (area element ``sqrt(1 + r^2/(4 f^2)) r dr dphi``)."""
        x, w = np.polynomial.legendre.leggauss(24)
        r = 0.5 * self.hub_radius * (x + 1.0)
        dA = 2.0 * np.pi * r * np.sqrt(1.0 + (r / (2.0 * self.focal_length)) ** 2) * 0.5 * self.hub_radius * w
        z = r * r / (4.0 * self.focal_length)
        m = areal_density * dA.sum()
        zc = float(areal_density * (dA * z).sum() / m)
        Izz = areal_density * (dA * r * r).sum()
        Ixx = areal_density * (dA * (0.5 * r * r + (z - zc) ** 2)).sum()
        return float(m), zc, np.diag([Ixx, Ixx, Izz])

    # ------------------------------------------------------------------ hinges
    def hinge_nodes(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Node ids ``(center (2,), petal (2,))`` of the two hinge points of petal ``k``."""
        jc = [int(round(f * self.n_center)) for f in self.hinge_fractions]
        jp = [int(round(f * self.n_circ)) for f in self.hinge_fractions]
        c = self.center_mesh.node_sets[f"edge{k}"][jc]
        p = self.petal_mesh(k).node_sets["hinge_edge"][jp]
        return c, p

    def hinge_edge_nodes(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Edge nodes ``(center, petal)`` between (and including) the two hinge points of petal
        ``k``: what its hinge brackets are bonded to."""
        cn, pn = self.hinge_nodes(k)
        out = []
        for edge, ends in ((self.center_mesh.node_sets[f"edge{k}"], cn),
                           (self.petal_mesh(k).node_sets["hinge_edge"], pn)):
            i0, i1 = (int(np.flatnonzero(edge == n)[0]) for n in ends)
            out.append(edge[min(i0, i1):max(i0, i1) + 1])
        return out[0], out[1]

    def hinge_points(self, k: int) -> np.ndarray:
        """Deployed positions ``(2, 3)`` [m] of the hinge points of petal ``k``."""
        c, _ = self.hinge_nodes(k)
        return self.center_mesh.nodes[c]

    def edge_tangent(self, k: int) -> np.ndarray:
        """Unit tangent of octagon edge ``k`` (counter-clockwise seen from +z)."""
        a = np.radians(45.0 * k)
        return np.array([-np.sin(a), np.cos(a), 0.0])

    def fold_axis(self, k: int, forward: bool) -> np.ndarray:
        """Unit hinge axis of petal ``k`` about which folding is a positive rotation."""
        # a positive rotation about the counter-clockwise tangent moves the petal to -z (backward)
        t = self.edge_tangent(k)
        return -t if forward else t

    def fold_transform(self, k: int, forward: bool, angle: float) -> tuple[np.ndarray, np.ndarray]:
        """Rigid transform ``x -> R x + t`` that folds petal ``k`` by ``angle`` [rad]."""
        R = Rotation.from_rotvec(angle * self.fold_axis(k, forward)).as_matrix()
        p = self.hinge_points(k)[0]
        return R, p - R @ p

    # ------------------------------------------------------------------ points of interest
    def q0_node(self, k: int) -> int:
        """Petal node at the midpoint of the rim (the paper's Q0)."""
        return int(self.petal_mesh(k).node_sets["rim_mid"][0])

    def jq0_node(self, k: int) -> int:
        """Center-mirror node at the midpoint of edge ``k`` (the paper's hinge joint JQ0)."""
        e = self.center_mesh.node_sets[f"edge{k}"]
        if len(e) % 2 == 0:
            raise InputError("mesh.center_n: must be even so that the edge midpoint JQ0 is a node")
        return int(e[len(e) // 2])
