"""The model-building API: :class:`System` (one class; long for its builder methods' parameters).

Everything is given in global coordinates of the *initial* configuration [SI]; body-fixed data
(offsets, axes) are derived by the library. Builder methods return typed handles
(:mod:`petalsim.mbs.handles`); :meth:`System.simulate` returns a
:class:`petalsim.mbs.results.Results`.
"""
from __future__ import annotations

import numpy as np

from ..errors import ConvergenceError, InputError, require_finite, require_positive
from ..solvers import GeneralizedAlpha, check_run_arguments, integrate
from .assembly import Assembly
from .bodies import Ground, RigidBody, ShellBody, _vec3
from .constraints import AngleConstraint, Attachment, FixDofs, FixRigid
from .hybrid import HybridBody, frame_pose
from .hybrid_weld import HybridWeld
from .forces import BodyTorque, JointTorque, PointForce, TorsionalSpringDamper
from .handles import BodyHandle, ConstraintHandle, ForceHandle, JointHandle
from .joints import Revolute
from .kinematics import RigidSide, ShellSide, shell_nodes_at
from .layout import SystemLayout, row_starts, switched_constraints, system_layout
from .results import Results


def _callable(name, fn):
    if not callable(fn):
        raise InputError(f"{name}: expected a function of time t [s], got {fn!r}")
    return fn


class System:
    """A multibody system: bodies, joints, constraints and force elements.

    Parameters
    ----------
    gravity
        Gravitational acceleration ``(3,)`` [m/s^2], global frame; ``None`` for none.

    Examples
    --------
    >>> import numpy as np, petalsim as ps
    >>> system = ps.System(gravity=(0.0, 0.0, -9.81))
    >>> link = system.add_rigid_body(mass=2.0, inertia=np.diag([0.01, 0.1, 0.1]),
    ...                              position=(0.5, 0.0, 0.0))
    >>> hinge = system.add_revolute(system.ground, link, point=(0.0, 0.0, 0.0), axis=(0.0, 1.0, 0.0))
    >>> out = system.simulate(t_end=0.01, dt=1e-3)
    >>> out.status.name, round(float(out.joint_angle(hinge)[-1]), 6)
    ('SUCCESS', 0.000817)
    """

    def __init__(self, gravity=(0.0, 0.0, 0.0)):
        self.gravity = np.zeros(3) if gravity is None else _vec3("gravity", gravity)
        self._bodies = [Ground()]
        self._handles = [BodyHandle(0, "ground", "ground")]
        self._n = 0
        self._constraints = []
        self._chandles = []
        self._forces = []
        self._points = []
        self._joints = []

    @property
    def ground(self) -> BodyHandle:
        """The fixed global frame."""
        return self._handles[0]

    @property
    def n_coordinates(self) -> int:
        return self._n

    def bodies(self) -> tuple:
        """Handles of every body except the ground, in the order they were added."""
        return tuple(self._handles[1:])

    def body_mass(self, body) -> float:
        """Mass [kg] of a rigid body or shell (handle)."""
        b = self._body(body)
        if b.kind == "ground":
            raise InputError("body: the ground has no mass")
        return float(b.mass) if b.kind in ("rigid", "hybrid") else float(b.element.mass)

    def coordinate_slice(self, body) -> slice:
        """Where the coordinates of ``body`` (a handle) sit in the system's coordinate vector:
        rigid bodies ``(r (3) [m], Euler parameters (4))``, shells their element-set vector."""
        b = self._body(body)
        if b.kind == "ground":
            raise InputError("body: the ground has no coordinates")
        return slice(b.offset, b.offset + b.n)

    def hybrid_body(self, body) -> HybridBody:
        """The :class:`~petalsim.mbs.hybrid.HybridBody` of a handle from :meth:`add_hybrid_shell`
        (its modal maps, mass matrix and residual)."""
        b = self._body(body)
        if b.kind != "hybrid":
            raise InputError(f"body: expected a hybrid-coordinate body, got a {b.kind} body")
        return b

    def joints(self) -> tuple:
        """Handles of every joint, in the order they were added."""
        return tuple(h for h, _ in self._joints)

    def layout(self) -> SystemLayout:
        """Where each body's coordinates and each joint's and constraint's multiplier rows sit
        (the rows in :mod:`petalsim.mbs.layout`'s order, the same as the compiled model's)."""
        n_rigid = sum(1 for b in self._bodies if b.kind == "rigid")
        cons = self._constraints + switched_constraints(self._forces)
        row0 = {id(c): int(r) for c, r in zip(cons, row_starts(cons, n_rigid))}
        return system_layout(self, lambda c: row0[id(c)])

    # ------------------------------------------------------------------ helpers
    def _body(self, handle, name="body"):
        if not isinstance(handle, BodyHandle) or handle.index >= len(self._bodies) \
                or self._handles[handle.index] is not handle:
            raise InputError(f"{name}: expected a body handle of this system, got {handle!r}")
        return self._bodies[handle.index]

    def _joint(self, handle, name="joint"):
        if not isinstance(handle, JointHandle) or handle.index >= len(self._joints) \
                or self._joints[handle.index][0] is not handle:
            raise InputError(f"{name}: expected a joint handle of this system, got {handle!r}")
        return self._joints[handle.index][1]

    def _name(self, name, prefix, seq):
        return name if name is not None else f"{prefix}{len(seq)}"

    def _add_body(self, body) -> BodyHandle:
        body.offset = self._n
        self._n += body.n
        h = BodyHandle(len(self._bodies), body.name, body.kind)
        self._bodies.append(body)
        self._handles.append(h)
        return h

    def _add_constraint(self, c, kind) -> ConstraintHandle:
        h = ConstraintHandle(len(self._chandles), c.name, kind)
        self._constraints.append(c)
        self._chandles.append((h, c))
        return h

    def _add_force(self, f) -> ForceHandle:
        h = ForceHandle(len(self._forces), f.name, f.kind)
        self._forces.append(f)
        return h

    # ------------------------------------------------------------------ bodies
    def add_rigid_body(self, mass, inertia, position, orientation=None, velocity=(0.0, 0.0, 0.0),
                       angular_velocity=(0.0, 0.0, 0.0), name=None) -> BodyHandle:
        """Add a rigid body.

        Parameters
        ----------
        mass
            [kg], > 0.
        inertia
            ``(3, 3)`` about the centre of mass in body axes [kg m^2] (or 3 principal moments):
            symmetric positive definite, satisfying the triangle inequality.
        position, velocity
            Centre of mass and its velocity ``(3,)`` [m], [m/s], global.
        orientation
            Body axes: rotation matrix ``(3, 3)`` (columns = body axes in global) or Euler
            parameters ``(e0, e1, e2, e3)``; default identity.
        angular_velocity
            ``(3,)`` [rad/s], global.

        Raises
        ------
        InputError
            Naming the invalid argument.
        """
        body = RigidBody(self._name(name, "body", self._bodies), mass, inertia, position, orientation,
                         velocity, angular_velocity)
        return self._add_body(body)

    def add_hybrid_shell(self, frame, element_set, interface, n_modes, frame_reference=None,
                        damping=0.0, name=None, markers=()) -> BodyHandle:
        """Add a shell as a floating-frame body (hybrid coordinate method,
        :mod:`petalsim.mbs.hybrid`) on the rigid body ``frame``: ``n_modes`` fixed-interface modes
        of ``element_set`` clamped at the ``interface`` nodes (indices or a node-set name),
        carried by the frame's motion. ``frame_reference``: the frame's pose ``(position (3,),
        rotation (3, 3))`` in the element set's reference configuration (default: the frame's
        initial pose); the shell starts undeformed, moved rigidly with the frame.
        ``damping``: Kelvin-Voigt beta [s], modally ``beta omega_k^2``. ``markers``: node sets
        (indices or names) where rigid bodies will be attached (:meth:`attach`); each adds six
        static shapes to the basis (``n_modes + 6 len(markers)`` Ritz modes). Returns the handle of the
        modal coordinates ``eta (n_modes,)`` [sqrt(kg) m] (the frame keeps its own handle: joints,
        drives and forces act on it)."""
        fb = self._body(frame, "frame")
        if fb.kind != "rigid":
            raise InputError("frame: expected a rigid body (the reference frame)")
        if not isinstance(n_modes, (int, np.integer)) or isinstance(n_modes, bool) or n_modes < 0:
            raise InputError(f"n_modes: must be a whole number >= 0, got {n_modes!r}")
        nodes = self._node_list(element_set.mesh, interface, "interface", "the mesh")
        ref = (fb.q0() if frame_reference is None else
               frame_pose(_vec3("frame_reference[0]", frame_reference[0]), frame_reference[1]))
        d = require_positive("damping", damping, allow_zero=True)
        marks = [self._node_list(element_set.mesh, m, "markers", "the mesh") for m in markers]
        body = HybridBody(self._name(name, "hybrid", self._bodies), fb, element_set, nodes, int(n_modes), ref, d,
                         marks)
        return self._add_body(body)

    def add_shell(self, element_set, q0=None, qdot0=None, velocity=None, angular_velocity=None,
                  center=(0.0, 0.0, 0.0), damping=0.0, name=None) -> BodyHandle:
        """Add an ANCF shell body built on ``element_set`` (e.g. ``KirchhoffShell``).

        Parameters
        ----------
        q0
            Initial coordinates ``(n_dof,)``; default ``element_set.q_ref`` (stress free).
        qdot0
            Initial coordinate rates ``(n_dof,)``; or give a rigid motion by ``velocity`` [m/s]
            and ``angular_velocity`` [rad/s] about ``center`` [m] (global).
        damping
            Kelvin-Voigt structural damping coefficient beta [s]: ``f_d = beta K_mat(q) q'``
            (stiffness proportional for small vibrations: modal damping ratio beta omega / 2).
        """
        body = ShellBody(self._name(name, "shell", self._bodies), element_set, q0, qdot0, damping)
        if qdot0 is None and (velocity is not None or angular_velocity is not None):
            vel = np.zeros(3) if velocity is None else _vec3("velocity", velocity)
            w = np.zeros(3) if angular_velocity is None else _vec3("angular_velocity", angular_velocity)
            c = _vec3("center", center)
            C = body.q_init.reshape(-1, 3).copy()
            V = np.cross(w, C)                         # omega x (gradient) on every block
            pos_blocks = body.position_dofs[:, 0] // 3
            V[pos_blocks] = vel + np.cross(w, C[pos_blocks] - c)
            body.qd_init = V.ravel()
        return self._add_body(body)

    # ------------------------------------------------------------------ joints
    def add_revolute(self, body_a, body_b, point=None, axis=None, *, points=None, initial_angle=0.0,
                     name=None) -> JointHandle:
        """Add a revolute joint; ``body_b`` turns relative to ``body_a`` about ``axis``.

        Parameters
        ----------
        point
            A point ``(3,)`` [m] on the axis (rigid bodies and ground).
        axis
            Direction ``(3,)`` of the axis (normalized here); default: through ``points``.
        points
            Hinge points ``(K, 3)`` [m] on the axis: required (K >= 2) when a body is an ANCF
            shell; each must be a node of every shell in the joint (coincident nodes on the common
            edge). Spherical joint at the first point, perpendicular-displacement equations at
            the others (see :mod:`petalsim.mbs.joints`).
        initial_angle
            Joint angle [rad] in the initial configuration (the angle is counted from there).
        """
        a = self._body(body_a, "body_a")
        b = self._body(body_b, "body_b")
        if body_a is body_b:
            raise InputError("body_b: a joint needs two different bodies, got body_a again")
        if a.kind == "ground" and b.kind == "ground":
            raise InputError("body_b: a joint needs two different bodies, got ground twice")
        if points is None:
            if point is None:
                raise InputError("point: give point (3,) or points (K, 3)")
            P = _vec3("point", point)[None, :]
        else:
            P = np.atleast_2d(np.asarray(points, dtype=float))
            if P.ndim != 2 or P.shape[1] != 3 or not np.all(np.isfinite(P)):
                raise InputError(f"points: expected finite (K, 3) coordinates, got shape {P.shape}")
        init = require_finite("initial_angle", initial_angle)
        nm = self._name(name, "joint", self._joints)
        j = Revolute(nm, a, b, P, axis, init)
        h = JointHandle(len(self._joints), nm)
        self._joints.append((h, j))
        self._constraints.append(j)
        self._points.append(P)
        return h

    def add_servo(self, joint, angle_fn, rate_fn=None, accel_fn=None, name=None,
                  breakpoints=()) -> ConstraintHandle:
        """Prescribe the joint angle ``theta(t) = angle_fn(t)`` [rad].

        The drive torque is the constraint's multiplier (reported in ``out.joint_torque``).
        ``rate_fn`` and ``accel_fn`` (derivatives of ``angle_fn``) are used for consistent
        initial conditions; central differences of ``angle_fn`` otherwise. ``breakpoints``
        [s]: times where the law is not smooth (its start, its end, a table's knots), at which
        error-controlled steps end instead of stepping across.
        """
        j = self._joint(joint)
        _callable("angle_fn", angle_fn)
        if rate_fn is not None:
            _callable("rate_fn", rate_fn)
        if accel_fn is not None:
            _callable("accel_fn", accel_fn)
        bp = np.atleast_1d(np.asarray(breakpoints, dtype=float)) if np.size(breakpoints) else np.zeros(0)
        if bp.ndim != 1 or not np.all(np.isfinite(bp)) or np.any(bp < 0):
            raise InputError(f"breakpoints: must be times >= 0 [s], got {breakpoints!r}")
        c = AngleConstraint(self._name(name, f"{j.name}.servo", []), j, angle_fn, rate_fn, accel_fn,
                            breakpoints=bp)
        return self._add_constraint(c, "servo")

    def add_torsional_spring_damper(self, joint, stiffness, damping=0.0, target_angle=0.0, latch=False,
                                    name=None, latch_angle=None, release_time=0.0, start_time=0.0) -> ForceHandle:
        """Torque ``-r(t) stiffness (theta - target_angle) - damping theta'`` on a revolute joint.

        ``stiffness`` [N m/rad] >= 0, ``damping`` [N m s/rad] >= 0. With ``latch=True`` the joint
        locks when the angle reaches ``latch_angle`` (default ``target_angle``; a preloaded spring
        has its free angle beyond the stop) in a perfectly plastic, momentum-conserving impact.
        ``release_time`` [s] >= 0: the spring's torque rises smoothly from 0 at ``start_time`` to
        full ``release_time`` later (:func:`petalsim.mbs.forces.release_ramp`; 0 = at once).
        ``start_time`` [s] >= 0: until then a release latch holds the joint at its initial angle
        (it lets go at the first step that reaches ``start_time``).
        """
        j = self._joint(joint)
        k = require_positive("stiffness", stiffness, allow_zero=True)
        c = require_positive("damping", damping, allow_zero=True)
        t = require_finite("target_angle", target_angle)
        rt = require_positive("release_time", release_time, allow_zero=True)
        st = require_positive("start_time", start_time, allow_zero=True)
        la = None if latch_angle is None else require_finite("latch_angle", latch_angle)
        f = TorsionalSpringDamper(self._name(name, f"{j.name}.spring", self._forces), j, k, c, t, bool(latch), la,
                                  release_time=rt, start_time=st)
        return self._add_force(f)

    def add_joint_torque(self, joint, torque_fn, name=None) -> ForceHandle:
        """Torque ``torque_fn(t)`` [N m] on ``body_b`` about the joint axis (reaction on ``body_a``)."""
        j = self._joint(joint)
        f = JointTorque(self._name(name, f"{j.name}.torque", self._forces), j, _callable("torque_fn", torque_fn))
        return self._add_force(f)

    # ------------------------------------------------------------------ loads
    def add_force(self, body, point, force_fn, name=None) -> ForceHandle:
        """Force ``force_fn(t) -> (3,)`` [N], global, at a material ``point`` [m] (initial
        configuration) of a rigid body or at the shell node there."""
        bd = self._body(body)
        _callable("force_fn", force_fn)
        P = _vec3("point", point)
        if bd.kind == "ground":
            raise InputError("body: a force on the ground has no effect")
        if bd.kind == "rigid":
            side = RigidSide(bd)
            loc = side.to_body_point(P)
        else:
            side = ShellSide(bd, shell_nodes_at(bd, P[None], "point"))
            loc = None
        return self._add_force(PointForce(self._name(name, "force", self._forces), side, loc, force_fn))

    def add_torque(self, body, torque_fn, reaction_body=None, name=None) -> ForceHandle:
        """Torque ``torque_fn(t) -> (3,)`` [N m], global, on a rigid body; ``-torque`` on
        ``reaction_body`` if given (an internal torque)."""
        bd = self._body(body)
        _callable("torque_fn", torque_fn)
        if bd.kind != "rigid":
            raise InputError("body: torques act on rigid bodies only (use add_joint_torque for shells)")
        rb = None
        if reaction_body is not None:
            rb = self._body(reaction_body, "reaction_body")
            if rb is bd:
                raise InputError("reaction_body: must differ from body")
            if rb.kind == "shell":
                raise InputError("reaction_body: must be a rigid body or the ground")
        return self._add_force(BodyTorque(self._name(name, "torque", self._forces), bd, torque_fn, rb))

    # ------------------------------------------------------------------ constraints
    @staticmethod
    def _node_list(mesh, nodes, name, where):
        """Sorted unique node indices of ``mesh`` from indices or a node-set name (None: all);
        ``where`` names the mesh's owner in the error."""
        if nodes is None:
            return np.arange(mesh.n_nodes)
        if isinstance(nodes, str):
            sets = getattr(mesh, "node_sets", {})
            if nodes not in sets:
                raise InputError(f"{name}: no node set {nodes!r} in {where} (have {sorted(sets)})")
            nodes = sets[nodes]
        arr = np.unique(np.asarray(nodes, dtype=np.int64).ravel())
        if arr.size == 0 or arr.min() < 0 or arr.max() >= mesh.n_nodes:
            raise InputError(f"{name}: node indices must lie in 0..{mesh.n_nodes - 1}")
        return arr

    def fix(self, body, nodes=None, dofs="all", name=None) -> ConstraintHandle:
        """Hold a rigid body (pose) or shell nodes at their initial values.

        ``nodes``: node indices or a node-set name (shells; default all); ``dofs``: ``"all"``
        (position and both gradients) or ``"position"``.
        """
        bd = self._body(body)
        nm = self._name(name, "fix", self._chandles)
        if bd.kind == "ground":
            raise InputError("body: the ground is fixed already")
        if bd.kind == "rigid":
            if nodes is not None:
                raise InputError("nodes: only for shell bodies")
            return self._add_constraint(FixRigid(nm, bd), "fix")
        nd = self._node_list(bd.mesh, nodes, "nodes", f"shell {bd.name!r}")
        if dofs == "all":
            loc = (9 * nd[:, None] + np.arange(9)).ravel()
            lr = np.tile([True] * 3 + [False] * 6, nd.size)
        elif dofs == "position":
            loc = (9 * nd[:, None] + np.arange(3)).ravel()
            lr = np.ones(loc.size, dtype=bool)
        else:
            raise InputError(f"dofs: must be 'all' or 'position', got {dofs!r}")
        return self._add_constraint(FixDofs(nm, bd.offset + loc, bd.q_init[loc], lr), "fix")

    def attach(self, shell, body, nodes, name=None) -> ConstraintHandle:
        """Attach shell nodes rigidly (position and both gradients) to a rigid body or the ground.
        On a modal shell (:meth:`add_hybrid_shell`) the rigid body is welded to the nodes' marker
        (:class:`petalsim.mbs.hybrid_weld.HybridWeld`: their mean displacement and rotation, six equations)."""
        sh = self._body(shell, "shell")
        bd = self._body(body, "body")
        if sh.kind == "hybrid":
            if bd.kind != "rigid" or bd is sh.frame:
                raise InputError("body: expected a rigid body other than the modal shell's frame")
            nd = self._node_list(sh.element.mesh, nodes, "nodes", f"shell {sh.name!r}")
            return self._add_constraint(HybridWeld(self._name(name, "attach", self._chandles), sh, bd, nd),
                                        "attachment")
        if sh.kind != "shell":
            raise InputError("shell: expected an ANCF shell body")
        if bd is sh:
            raise InputError("body: must differ from shell")
        if bd.kind == "ground":
            return self.fix(shell, nodes=nodes, dofs="all", name=name)
        if bd.kind != "rigid":
            raise InputError("body: expected a rigid body or the ground")
        nd = self._node_list(sh.mesh, nodes, "nodes", f"shell {sh.name!r}")
        return self._add_constraint(Attachment(self._name(name, "attach", self._chandles), sh, nd, bd),
                                    "attachment")

    # ------------------------------------------------------------------ run
    def _initial_state(self):
        q = np.zeros(self._n)
        v = np.zeros(self._n)
        for b in self._bodies[1:]:
            sl = slice(b.offset, b.offset + b.n)
            if b.kind == "rigid":
                q[sl], v[sl] = b.q0(), b.qd0()
            elif b.kind == "hybrid":
                q[sl], v[sl] = 0.0, 0.0
            else:
                q[sl], v[sl] = b.q_init, b.qd_init
        return q, v

    def compile(self) -> Assembly:
        """The compiled equations (:class:`petalsim.mbs.assembly.Assembly`)."""
        return Assembly(self)

    def simulate(self, t_end, dt, rho_inf=0.9, output_every=1, newton=None, throw=False,
                 check_redundancy=True, step_control=None):
        """Integrate from t = 0 to ``t_end`` [s] with step ``dt`` [s] (index-3 generalized-alpha).

        Parameters
        ----------
        rho_inf
            Spectral radius at infinite frequency in [0, 1] (1: no numerical damping).
        output_every
            Store every ``output_every``-th step (and the last one).
        newton
            :class:`petalsim.solvers.NewtonOptions`.
        throw
            Raise :class:`petalsim.errors.ConvergenceError` (with ``.partial``) if the run stops
            early; by default the partial results are returned with ``status``/``message``.
        check_redundancy
            Check the constraint Jacobian for dependent equations first (small systems).
        step_control
            :class:`petalsim.solvers.StepControl`: error-controlled steps (``dt`` the first; the
            outputs every ``output_every * dt`` interpolated inside longer steps; steps end at the
            servos' and springs' breakpoints); None: fixed steps ``dt``.

        Returns
        -------
        petalsim.mbs.results.Results
        """
        check_run_arguments(t_end, dt, output_every)
        GeneralizedAlpha(rho_inf)
        model = self.compile()
        if check_redundancy:
            model.check_redundancy()
        rec = integrate(model, t_end, dt, rho_inf=rho_inf, output_every=output_every, newton=newton,
                        q0=model.q0, v0=model.v0, throw=False, step_control=step_control)
        out = Results.from_record(rec, model)
        if throw and not out.success:
            raise ConvergenceError(out.message, partial=out)
        return out
