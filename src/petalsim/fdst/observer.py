"""The F-DST quantities of one state of the model: what :mod:`petalsim.fdst.metrics` defines,
computed from the bodies' coordinates (each body against its own rigid frame; surface figures
as area integrals over the elements' quadrature points)."""
from __future__ import annotations

import numpy as np

from ..mbs.rotation import rotation_matrix
from . import metrics as mt
from ._metrics_numba import quadrature_positions_kernel
from .names import SUBMIRRORS
from .model import FdstModel
from .optics import MAP_RULE, ApertureOptics


def submirror_meshes(geometry) -> list:
    """The deployed meshes of C, A1..A8."""
    return [geometry.center_mesh] + [geometry.petal_mesh(k) for k in range(8)]


def mesh_cells(meshes):
    """The sub-mirrors' quads stacked over one node numbering ``(n_q, 4)`` and the sub-mirror id
    of each ``(n_q,)`` (0 = C, 1..8 = A1..A8)."""
    offsets = np.cumsum([0] + [mesh.n_nodes for mesh in meshes])
    quads = np.vstack([mesh.quads + off for mesh, off in zip(meshes, offsets[:-1])])
    ids = np.concatenate([np.full(mesh.n_elements, i) for i, mesh in enumerate(meshes)])
    return quads, ids


class FdstObserver:
    """Computes the metrics of one state of an :class:`FdstModel` (definitions in
    :mod:`petalsim.fdst.metrics`): each body's deformation against its own rigid frame (a petal's
    hinge bracket, the hub for the center mirror), surface figures as area integrals over the
    elements' quadrature points."""

    def __init__(self, model: FdstModel):
        self.m = model
        sysm = model.system
        self.bodies = [model.center] + list(model.petals)
        self.slices = [sysm.coordinate_slice(h) for h in self.bodies]
        # hybrid-coordinate sub-mirrors: (their body, its frame's coordinate slice)
        self.hybrid = {}
        for i, h in enumerate(self.bodies):
            if h.kind == "hybrid":
                b = sysm.hybrid_body(h)
                self.hybrid[i] = (b, slice(b.frame.offset, b.frame.offset + 7))
        self.sc_slice = None if model.spacecraft is None else sysm.coordinate_slice(model.spacecraft)
        self.bracket_slices = [sysm.coordinate_slice(h) for h in model.brackets]
        # every hinge bracket (both sides): part of the mirror when its momentum rate is summed
        # (each hinge's center-side bracket, then its petal-side one: the order they were added)
        pairs = zip(model.center_brackets, model.brackets)
        self.all_brackets = [(sysm.coordinate_slice(h), sysm.body_mass(h)) for pair in pairs for h in pair]
        geo = model.geometry
        self.focal_length = geo.focal_length
        self.meshes = submirror_meshes(geo)
        els = [model.elements[n] for n in SUBMIRRORS]
        self.rules = [el.surface_rule(4) for el in els]
        # the sub-mirrors' reference points, normals, weights and offsets, stacked (surface RMS)
        self._rule_stack = (np.vstack([r.points.reshape(-1, 3) for r in self.rules]),
                            np.vstack([r.normals.reshape(-1, 3) for r in self.rules]),
                            np.concatenate([r.weights.ravel() for r in self.rules]),
                            np.cumsum([0] + [r.weights.size for r in self.rules]).astype(np.int64))
        # the rules' value rows and coefficient rows stacked over the sub-mirrors, the rows
        # offset into their coordinates concatenated (C, A1..A8): one compiled pass per frame
        n_coef = np.cumsum([0] + [el.n_dof // 3 for el in els])
        self._position_stack = (
            np.ascontiguousarray(np.vstack([r.shape for r in self.rules]), dtype=float),
            np.ascontiguousarray(np.vstack([r.ecoef + n_coef[i] for i, r in enumerate(self.rules)]),
                                 dtype=np.int64))
        self.q0_nodes = [geo.q0_node(k) for k in range(8)]
        self.jq0_nodes = [geo.jq0_node(k) for k in range(8)]
        # each petal's optical axis in its folded start: the deployed +z, folded with it
        self.petal_axes0 = [geo.fold_transform(k, bool(model.forward[k]), model.fold_angles[k])[0][:, 2]
                            for k in range(8)]
        self.rim = [mesh.node_sets["rim"] for mesh in self.meshes[1:]]
        self.mass_h = [el.scalar_mass_matrix for el in els]
        # the sums of each scalar mass matrix's position-coefficient rows: (Mh A)[0::3].sum(0) as
        # one product with A
        self._position_row_sums = [np.asarray(Mh[0::3].sum(axis=0)).ravel() for Mh in self.mass_h]
        self.initial = None
        self.optics_spec = model.scenario.optics
        self._optics = None
        self._map_stack = None
        #: ``(q, hub origin, hub rotation)`` of the last deployed frame (None before)
        self.aperture_state = None

    @property
    def optics(self) -> ApertureOptics:
        """The aperture optics (built at the first deployed frame: pupil grid, Zernike fit)."""
        if self._optics is None:
            els = [self.m.elements[n] for n in SUBMIRRORS]
            map_rules = [el.surface_rule(MAP_RULE) for el in els]
            n_coef = np.cumsum([0] + [el.n_dof // 3 for el in els])
            self._map_stack = (
                np.ascontiguousarray(np.vstack([r.shape for r in map_rules]), dtype=float),
                np.ascontiguousarray(np.vstack([r.ecoef + n_coef[i] for i, r in enumerate(map_rules)]),
                                     dtype=np.int64))
            self._optics = ApertureOptics(self.rules, map_rules, self.meshes, self.focal_length,
                                          self.m.geometry.aperture_radius, self.optics_spec)
        return self._optics

    def map_points(self, state=None) -> np.ndarray:
        """The map rule's current points ``(p, 3)`` in the ideal mirror's frame of a deployed
        ``state`` (:attr:`aperture_state` by default)."""
        q, t_hub, R_hub = self.aperture_state if state is None else state
        self.optics                                           # builds the map rule's stack
        shape, ecoef = self._map_stack
        x = np.empty((shape.shape[0] * shape.shape[1], 3))
        quadrature_positions_kernel(self._surface_coefficients(q), ecoef, shape, x)
        return (x - t_hub) @ R_hub

    # ---------------------------------------------------------------- state access
    def coords(self, q, i) -> np.ndarray:
        """ANCF coordinates of sub-mirror ``i`` (0 = C, 1..8 = A1..A8): its own, or those
        equivalent to a hybrid-coordinate petal's frame pose and modal coordinates."""
        if i in self.hybrid:
            cached = getattr(self, "_hybrid_coords", None)   # set only during __call__
            if cached is not None and cached[0] is q and i in cached[1]:
                return cached[1][i]
            b, fsl = self.hybrid[i]
            c = b.ancf_coordinates(q[fsl], q[self.slices[i]])
            if cached is not None and cached[0] is q:
                cached[1][i] = c
            return c
        return q[self.slices[i]]

    def _nodes(self, q, i):
        return self.coords(q, i).reshape(-1, 3, 3)

    @staticmethod
    def _pose(q, sl):
        x = q[sl]
        return x[:3].copy(), rotation_matrix(x[3:7])

    def hub_frame(self, q):
        """Hub origin (the mirror vertex) [m] and rotation ``(3, 3)`` from the initial frame."""
        if self.sc_slice is None:
            return np.zeros(3), np.eye(3)
        r, A = self._pose(q, self.sc_slice)
        r0, A0 = self.initial["spacecraft"]
        R = A @ A0.T
        return r - R @ r0, R                      # x -> R x + t maps initial to current

    def bracket_frames(self, q):
        """``(R, t)`` of every petal's root bracket: initial -> current rigid transform."""
        out = []
        for sl, (r0, A0) in zip(self.bracket_slices, self.initial["brackets"]):
            r, A = self._pose(q, sl)
            R = A @ A0.T
            out.append((R, r - R @ r0))
        return out

    def mesh_cells(self):
        return mesh_cells(self.meshes)

    def _start(self, q):
        self.initial = {"pos": [self._nodes(q, i)[:, 0, :].copy() for i in range(9)],
                        "sat": None, "brackets": [self._pose(q, sl) for sl in self.bracket_slices]}
        if self.sc_slice is not None:
            self.initial["spacecraft"] = self._pose(q, self.sc_slice)
        self.initial["sat"] = self.satellite_position(q)

    def __call__(self, t, q, v, acc, outputs, newton_it, with_surface, surfaces=None):
        """The metrics of one state; ``surfaces``: its ``(quadrature points, sub-mirror RMS,
        hybrid-coordinate sub-mirrors' ANCF coordinates)`` if already computed
        (:meth:`surfaces_of_states`)."""
        # each modal sub-mirror's coordinates once per output
        self._hybrid_coords = (q, dict(surfaces[2]) if surfaces is not None else {})
        try:
            return self._observe(t, q, v, acc, outputs, newton_it, with_surface, surfaces)
        finally:
            self._hybrid_coords = None

    def _surface_coefficients(self, q) -> np.ndarray:
        return np.concatenate([self.coords(q, i) for i in range(len(self.rules))]).reshape(-1, 3)

    def surfaces_of_states(self, Q) -> list:
        """For each state ``Q[k]`` the sub-mirrors' current quadrature points ``(n_pts, 3)``, their
        surface RMS ``(9,)`` (as :meth:`surface_figures` computes them) and the hybrid-coordinate
        sub-mirrors' ANCF coordinates ``{i: (n_dof,)}`` (reused by :meth:`__call__`), the
        states split over the threads: one compiled call per thread for a group of outputs."""
        from ..threads import map_chunks
        from ._metrics_numba import states_surfaces_kernel
        X, N, w_all, start = self._rule_stack
        shape, ecoef = self._position_stack
        coords = [[self.coords(q, i) for i in range(len(self.rules))] for q in Q]
        QC = np.ascontiguousarray(np.array([np.concatenate(c).reshape(-1, 3) for c in coords]))
        modal = [{i: c[i] for i in self.hybrid} for c in coords]
        x = np.empty((len(Q), X.shape[0], 3))
        rms = np.empty((len(Q), len(self.rules)))

        def chunk(a, b):               # states a..b-1; the kernel releases the GIL
            states_surfaces_kernel(QC[a:b], ecoef, shape, X, N, w_all, start, x[a:b], rms[a:b])
        map_chunks(chunk, len(Q), min_chunk=1)
        return [(x[k], rms[k], modal[k]) for k in range(len(Q))]

    def _observe(self, t, q, v, acc, outputs, newton_it, with_surface, surfaces=None):
        if self.initial is None:
            self._start(q)
        pos = [self._nodes(q, i)[:, 0, :] for i in range(9)]
        X0 = self.initial["pos"]
        t_hub, R_hub = self.hub_frame(q)
        axis = R_hub[:, 2]
        frames = self.bracket_frames(q)
        pred = [X0[0] @ R_hub.T + t_hub] + [X0[k + 1] @ R.T + tr for k, (R, tr) in enumerate(frames)]
        defo = [p - pr for p, pr in zip(pos, pred)]
        opening = np.asarray(outputs["joint_angle"], float)
        ang = self.m.fold_angles - opening
        vals = {
            "hinge_angle": ang,
            "opening_angle": opening,
            "opening_rate": np.asarray(outputs["joint_rate"], float),
            "opening_accel": np.asarray(outputs["joint_accel"], float),
            "hinge_torque": np.asarray(outputs["joint_torque"], float),
            "q0_deformation": np.array([defo[k + 1][self.q0_nodes[k]] @ (frames[k][0] @ self.petal_axes0[k])
                                        for k in range(8)]),
            "jq0_deformation": np.array([defo[0][j] @ axis for j in self.jq0_nodes]),
            "hinge_z_displacement": np.array([pos[0][j, 2] - X0[0][j, 2] for j in self.jq0_nodes]),
        }
        rim_pts = np.vstack([pos[k + 1][self.rim[k]] for k in range(8)] + [pos[0]])
        vals["opening_radius"] = float(mt.distance_from_axis(rim_pts, t_hub, axis).max())
        vals["petal_opening_radius"] = mt.distance_from_axis(
            np.array([pos[k + 1][self.q0_nodes[k]] for k in range(8)]), t_hub, axis)
        dev, dx, dy = mt.pointing(np.array([0.0, 0.0, 1.0]), axis)
        vals.update(pointing_deviation=dev, pointing_deviation_x=dx, pointing_deviation_y=dy)
        vals["mirror_center_displacement"] = t_hub.copy()
        sat = self.satellite_position(q)
        vals["satellite_displacement"] = (sat - self.initial["sat"]) if sat is not None else np.full(3, np.nan)
        vals["center_force"] = -self.mirror_momentum_rate(q, v, acc)
        vals.update(self.surface_figures(q, ang, t_hub, R_hub, surfaces))
        for key in ("energy", "momentum_linear", "momentum_angular", "center_of_mass", "constraint_violation"):
            if key in outputs:
                vals[key] = np.asarray(outputs[key], float)
        vals["newton_iterations"] = float(newton_it)
        surface = None
        if with_surface:
            P = np.vstack(pos)
            surface = (P, P - np.vstack(X0), np.vstack(defo))
        return vals, surface

    def surface_figures(self, q, angles, t_hub, R_hub, surfaces=None) -> dict:
        """Per sub-mirror and whole-aperture surface RMS (area integrals at quadrature points);
        ``surfaces``: the state's ``(quadrature points, sub-mirror RMS)`` if already computed."""
        X, N, w_all, start = self._rule_stack
        if surfaces is not None:
            x_all, rms = surfaces[0], surfaces[1]
        else:
            shape, ecoef = self._position_stack
            x_all = np.empty((X.shape[0], 3))
            quadrature_positions_kernel(self._surface_coefficients(q), ecoef, shape, x_all)
            rms = mt.surface_rms_stacked(X, N, x_all, w_all, start)
        deployed = np.abs(angles) <= mt.DEPLOYED_TOLERANCE
        total = total_ptt = np.nan
        optics = ApertureOptics.undeployed(self.optics_spec.n_zernike)
        self.aperture_state = None
        if deployed.all() and not any(self.m.geometry.flat_petals):   # a flat plate is no mirror
            y = (x_all - t_hub) @ R_hub                       # back into the ideal mirror's frame
            d = mt.paraboloid_deviation(y, self.focal_length)
            total, total_ptt = mt.weighted_rms(d, w_all), mt.weighted_rms(d, w_all, y[:, :2])
            if self.optics_spec.enabled:
                self.aperture_state = (q, t_hub, R_hub)
                y_map = self.map_points() if self.optics_spec.psf else None
                optics = self.optics(y, y_map)
        return {"surface_rms": rms, "surface_rms_total": total, "surface_rms_total_ptt": total_ptt,
                "petal_deployed": deployed.astype(float), **optics}

    def satellite_position(self, q):
        if self.sc_slice is None:
            return None
        x = q[self.sc_slice]
        return x[:3] + rotation_matrix(x[3:7]) @ self.m.satellite_offset

    def mirror_momentum_rate(self, q, v, acc):
        """d/dt of the linear momentum of the mirror (shells and hinge brackets) [N]: the force
        the hub exerts on it."""
        total = np.zeros(3)
        for i, Mh in enumerate(self.mass_h):
            if i in self.hybrid:               # the inertial force's translation rows
                g = self.hybrid[i][0].gdofs
                total += self.hybrid[i][0].residual(q[g], v[g], acc[g])[:3]
                continue
            A = acc[self.slices[i]].reshape(-1, 3)
            total += self._position_row_sums[i] @ A   # position-coefficient rows (partition of unity)
        for sl, m in self.all_brackets:
            total += m * acc[sl][:3]
        return total
