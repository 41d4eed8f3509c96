"""Typed handles returned by the :class:`~petalsim.mbs.System` builder methods.

Handles are small frozen dataclasses; they identify an object of one system and are what the
results accessors (``out.position(body)``, ``out.joint_angle(joint)``) take.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class BodyHandle:
    """A body: ``kind`` is ``"ground"``, ``"rigid"``, ``"shell"`` or ``"hybrid"``."""

    index: int
    name: str
    kind: str


@dataclass(frozen=True)
class JointHandle:
    """A joint (revolute); its angle, rate, acceleration and torque are recorded."""

    index: int
    name: str


@dataclass(frozen=True)
class ConstraintHandle:
    """A constraint other than a joint (fix, attachment, servo, ...)."""

    index: int
    name: str
    kind: str


@dataclass(frozen=True)
class ForceHandle:
    """A force element (spring-damper, joint torque, point force, body torque)."""

    index: int
    name: str
    kind: str
