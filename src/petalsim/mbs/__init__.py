"""Flexible multibody systems: rigid bodies, ANCF shells, joints, drives.

Workflow::

    system = ps.System(gravity=(0, 0, -9.81))
    link = system.add_rigid_body(mass=2.0, inertia=np.diag([0.01, 0.1, 0.1]), position=(0.5, 0, 0))
    hinge = system.add_revolute(system.ground, link, point=(0, 0, 0), axis=(0, 1, 0))
    system.add_torsional_spring_damper(hinge, stiffness=5.0, damping=0.1, target_angle=0.0)
    out = system.simulate(t_end=2.0, dt=1e-3, rho_inf=0.9, output_every=10)
    out.joint_angle(hinge), out.energy, out.momentum_angular

Modules. Model: :mod:`~petalsim.mbs.system` (the builder API), :mod:`~petalsim.mbs.bodies`
(ground, rigid bodies with Euler parameters, ANCF shells), :mod:`~petalsim.mbs.hybrid` and
:mod:`~petalsim.mbs.hybrid_weld` (hybrid-coordinate shells), :mod:`~petalsim.mbs.joints` and
:mod:`~petalsim.mbs.revolute_batch` (revolute joints and hinge angles),
:mod:`~petalsim.mbs.constraints` (fix, attachment, servo/latch), :mod:`~petalsim.mbs.forces`
(spring-dampers, torques, point forces). Compiled equations: :mod:`~petalsim.mbs.assembly` (the
facade the integrator sees) over :mod:`~petalsim.mbs.layout` (coordinates and multiplier rows),
:mod:`~petalsim.mbs.scales`, :mod:`~petalsim.mbs.constraint_batch`,
:mod:`~petalsim.mbs.residual`, :mod:`~petalsim.mbs.iteration_matrix`,
:mod:`~petalsim.mbs.switching`, :mod:`~petalsim.mbs.corotation`,
:mod:`~petalsim.mbs.diagnostics` and :mod:`~petalsim.mbs.redundancy`. Results:
:mod:`~petalsim.mbs.results`; linearized modes: :mod:`~petalsim.mbs.modes`.
"""
from __future__ import annotations

from .handles import BodyHandle, ConstraintHandle, ForceHandle, JointHandle
from .system import System

__all__ = ["System", "BodyHandle", "JointHandle", "ConstraintHandle", "ForceHandle"]
