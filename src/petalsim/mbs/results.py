"""Time series of a multibody simulation: coordinates, joint quantities and diagnostics.

``out = system.simulate(...)`` gives a :class:`Results`. Series are sampled at the output
steps (``out.time (T,)``); per-step diagnostics of every accepted step are in ``out.steps``
(``time, h, newton_iterations, factorizations, constraint_violation``). A run that stops early
keeps what it computed, with ``out.status`` (a :class:`~petalsim.solvers.Status`) and
``out.message`` saying why.

Units SI, global frame; angles in rad.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..solvers import IntegrationRecord
from .handles import BodyHandle, ConstraintHandle, JointHandle
from .layout import SystemLayout
from .rotation import E_matrix, rotation_matrix


def _from_record(name, doc):
    return property(lambda self: getattr(self.record, name), doc=doc)


@dataclass(frozen=True, eq=False)
class Results:
    """Simulation results (see module docstring): the integrator's
    :class:`~petalsim.solvers.IntegrationRecord` read through the system's
    :class:`~petalsim.mbs.layout.SystemLayout`.

    Attributes (from the record)
    ----------------------------
    time : (T,) [s]
    q, v, acc : (T, n) coordinates, their rates and accelerations
    lam : (T, m) Lagrange multipliers
    outputs : dict of (T, ...) diagnostics
    steps : dict of per-step arrays
    stats : counts (steps, rejected steps, Newton iterations, factorizations, residuals)
    status, message : how the run ended
    """

    record: IntegrationRecord
    layout: SystemLayout

    time = _from_record("time", "output times (T,) [s]")
    q = _from_record("q", "coordinates (T, n)")
    v = _from_record("v", "coordinate rates (T, n)")
    acc = _from_record("acc", "coordinate accelerations (T, n)")
    lam = _from_record("lam", "Lagrange multipliers (T, m)")
    outputs = _from_record("outputs", "diagnostics, each (T, ...)")
    steps = _from_record("steps", "per accepted step: time, h, newton_iterations, factorizations, constraint_violation")
    stats = _from_record("stats", "counts of the run")
    status = _from_record("status", "a petalsim.solvers.Status")
    message = _from_record("message", "why the run ended")

    @classmethod
    def from_record(cls, rec: IntegrationRecord, model) -> "Results":
        """The results of a run of ``model`` (an :class:`~petalsim.mbs.assembly.Assembly`)."""
        return cls(rec, model.layout())

    # ------------------------------------------------------------------ status
    @property
    def success(self) -> bool:
        return self.status.success

    # ------------------------------------------------------------------ bodies
    def _body(self, body: BodyHandle):
        if not isinstance(body, BodyHandle) or body.index not in self.layout.bodies:
            raise InputError(f"body: expected a body handle of the simulated system, got {body!r}")
        kind, off, n = self.layout.bodies[body.index]
        if kind == "ground":
            raise InputError("body: the ground has no coordinates")
        return kind, off, n

    def coordinates(self, body: BodyHandle) -> np.ndarray:
        """All coordinates of a body ``(T, n_body)`` (rigid: r, p; shell: the ANCF vector)."""
        _, off, n = self._body(body)
        return self.q[:, off:off + n]

    def position(self, body: BodyHandle, node=None) -> np.ndarray:
        """Rigid body: centre of mass ``(T, 3)``. Shell: node positions ``(T, n_nodes, 3)``, or
        ``(T, 3)`` of one ``node``."""
        kind, off, n = self._body(body)
        if kind == "rigid":
            return self.q[:, off:off + 3]
        X = self.q[:, off:off + n].reshape(len(self.time), -1, 3, 3)[:, :, 0, :]
        return X if node is None else X[:, int(node)]

    def velocity(self, body: BodyHandle, node=None) -> np.ndarray:
        """Velocity of the centre of mass ``(T, 3)`` or of shell nodes (as :meth:`position`)."""
        kind, off, n = self._body(body)
        if kind == "rigid":
            return self.v[:, off:off + 3]
        X = self.v[:, off:off + n].reshape(len(self.time), -1, 3, 3)[:, :, 0, :]
        return X if node is None else X[:, int(node)]

    def euler_parameters(self, body: BodyHandle) -> np.ndarray:
        kind, off, _ = self._body(body)
        if kind != "rigid":
            raise InputError("body: orientation is defined for rigid bodies only")
        return self.q[:, off + 3:off + 7]

    def orientation(self, body: BodyHandle) -> np.ndarray:
        """Rotation matrices ``(T, 3, 3)`` of a rigid body (columns: body axes, global)."""
        return rotation_matrix(self.euler_parameters(body))

    def angular_velocity(self, body: BodyHandle) -> np.ndarray:
        """Global angular velocity ``(T, 3)`` [rad/s] of a rigid body."""
        p = self.euler_parameters(body)
        _, off, _ = self._body(body)
        return 2.0 * np.einsum("tij,tj->ti", E_matrix(p), self.v[:, off + 3:off + 7])

    # ------------------------------------------------------------------ joints
    def _j(self, joint: JointHandle) -> int:
        if not isinstance(joint, JointHandle) or joint.index not in self.layout.joints:
            raise InputError(f"joint: expected a joint handle of the simulated system, got {joint!r}")
        return self.layout.joints[joint.index]

    def _jseries(self, key, joint):
        i = self._j(joint)
        return self.outputs[key][:, i] if len(self.time) else np.zeros(0)

    def joint_angle(self, joint: JointHandle) -> np.ndarray:
        """Joint angle ``(T,)`` [rad], counted from the initial configuration plus initial_angle."""
        return self._jseries("joint_angle", joint)

    def joint_rate(self, joint: JointHandle) -> np.ndarray:
        """``d theta / dt`` ``(T,)`` [rad/s]."""
        return self._jseries("joint_rate", joint)

    def joint_accel(self, joint: JointHandle) -> np.ndarray:
        """``d^2 theta / dt^2`` ``(T,)`` [rad/s^2]."""
        return self._jseries("joint_accel", joint)

    def joint_torque(self, joint: JointHandle) -> np.ndarray:
        """Torque on body b about the axis from drives ``(T,)`` [N m]: spring-dampers, applied
        joint torques and the servo / latch reaction (minus its multiplier)."""
        return self._jseries("joint_torque", joint)

    def joint_force(self, joint: JointHandle) -> np.ndarray:
        """Reaction force on body b at the first hinge point ``(T, 3)`` [N], global."""
        i = self._j(joint)
        return self.outputs["joint_force"][:, i, :]

    def joint_multipliers(self, joint: JointHandle) -> np.ndarray:
        """All Lagrange multipliers of the joint's equations ``(T, m_joint)``."""
        self._j(joint)
        r0, m = self.layout.joint_rows[joint.index]
        return self.lam[:, r0:r0 + m]

    def multipliers(self, handle) -> np.ndarray:
        """Lagrange multipliers ``(T, m)`` of a joint or constraint (fix, attachment, servo).

        The constraint force on the coordinates is ``-Phi_q^T lambda``: for ``fix`` of shell
        nodes the reaction force on each fixed coordinate is ``-lambda`` [N, N m]; for a servo
        the drive torque is ``-lambda`` [N m].
        """
        if isinstance(handle, JointHandle):
            return self.joint_multipliers(handle)
        if not isinstance(handle, ConstraintHandle) or handle.index not in self.layout.constraint_rows:
            raise InputError(f"handle: expected a joint or constraint handle of the simulated system, got {handle!r}")
        r0, m = self.layout.constraint_rows[handle.index]
        return self.lam[:, r0:r0 + m]

    # ------------------------------------------------------------------ diagnostics
    def _series(self, key):
        return self.outputs.get(key, np.zeros(0))

    @property
    def energy(self) -> np.ndarray:
        """Total mechanical energy ``(T,)`` [J]: kinetic + gravity + strain + springs."""
        return self._series("energy")

    @property
    def kinetic_energy(self) -> np.ndarray:
        return self._series("kinetic_energy")

    @property
    def potential_energy(self) -> np.ndarray:
        return self._series("potential_energy")

    @property
    def momentum_linear(self) -> np.ndarray:
        """Total linear momentum ``(T, 3)`` [kg m/s]."""
        return self._series("momentum_linear")

    @property
    def momentum_angular(self) -> np.ndarray:
        """Total angular momentum about the origin ``(T, 3)`` [kg m^2/s]."""
        return self._series("momentum_angular")

    @property
    def center_of_mass(self) -> np.ndarray:
        """Centre of mass of the system ``(T, 3)`` [m]."""
        return self._series("center_of_mass")

    @property
    def constraint_violation(self) -> np.ndarray:
        """Largest constraint residual at the output steps ``(T,)`` as a length [m]
        (dimensionless equations times the model length scale); every step: ``steps``."""
        return self._series("constraint_violation")

    @property
    def newton_iterations(self) -> np.ndarray:
        """Newton iterations of every accepted step ``(n_steps,)``."""
        return self.steps["newton_iterations"]

    def to_xarray(self):
        """The diagnostics as an ``xarray.Dataset`` over ``time``."""
        import xarray as xr
        data = {}
        for k, v in self.outputs.items():
            dims = ("time",) + tuple(f"{k}_{i}" for i in range(v.ndim - 1))
            data[k] = (dims, v)
        return xr.Dataset(data, coords=dict(time=self.time), attrs=dict(status=self.status.name,
                                                                         message=self.message))
