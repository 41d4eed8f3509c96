"""The force residual ``M(q) q'' - Q(q, q', t) + Phi_q^T lambda`` of a compiled model (the cost
of every Newton iteration).

All ANCF shells in one stacked call of the element kernel
(:class:`~petalsim.mbs.shell_group.ShellGroup`; elastic and Kelvin-Voigt damping forces in the
same pass) where they stack, else one call per shell; the rigid bodies as arrays; the hybrid
bodies one by one; the force elements without their Jacobians; the constraint forces from the
first-order constraint batch, scattered with one ``np.bincount``.
"""
from __future__ import annotations

import logging

import numpy as np

from .shell_group import ShellGroup, StackingUnsupported

log = logging.getLogger(__name__)


def stacked_shells(shells, n, q0, coordinate_scale):
    """The stacked shell evaluation (:class:`~petalsim.mbs.shell_group.ShellGroup`) of two or
    more shells, or ``None``: with fewer shells, or when the shells do not stack (the reason is
    logged), or when the stack does not reproduce the per-shell forces at a perturbed state to
    1e-10 (a warning: the per-shell path is then used)."""
    if len(shells) < 2:
        return None
    try:
        grp = ShellGroup(shells)
    except StackingUnsupported as e:
        log.info("shells evaluated one by one: %s", e)
        return None
    rng = np.random.default_rng(1)
    q = q0 + 1e-6 * coordinate_scale * rng.standard_normal(n)
    v = 1e-2 * coordinate_scale * rng.standard_normal(n)
    ref = np.concatenate([sh.force(q[sh.sl], v[sh.sl]) for sh in shells])
    got = grp.forces(q, v)
    if not np.allclose(got, ref, rtol=1e-10, atol=1e-10 * max(np.abs(ref).max(), 1e-300)):
        log.warning("shells evaluated one by one: the stacked kernel differs from the per-shell "
                    "forces by %.3g N", float(np.abs(got - ref).max()))
        return None
    return grp


class Residual:
    """The residual of the model's parts: ``group`` (:class:`~petalsim.mbs.bodies.RigidGroup` or
    None), ``shells`` (:class:`~petalsim.mbs.shell_group.ShellBlock`), ``shell_group`` (their
    stack or None), ``hybrid`` bodies, ``forces``, gravity ``g`` and the first-order
    constraint ``batch`` (:class:`~petalsim.mbs.constraint_batch.ConstraintBatch`)."""

    def __init__(self, n, g, group, shells, shell_group, hybrid, forces, batch):
        self.n, self.g = n, g
        self.group, self.shells, self.shell_group = group, shells, shell_group
        self.hybrid, self.forces, self.batch = hybrid, forces, batch
        self._hybrid_gravity = g is not None and bool(np.any(g))
        self._jrows, self._jcols = batch.layout.jac_rows, batch.layout.jac_cols

    def __call__(self, t, q, v, a, lam):
        """``(r (n,), phi (m,))`` at the state."""
        n = self.n
        r = np.zeros(n)
        if self.group is not None:
            self.group.add_residual(q, v, a, self.g, r)
        if self.shell_group is not None:
            self.shell_group.add_residual(q, v, a, r)
        else:
            for sh in self.shells:
                sl = sh.sl
                r[sl] += sh.M @ a[sl] + sh.force(q[sl], v[sl]) - sh.fg
        for b in self.hybrid:
            g = b.gdofs
            r[g] += b.residual(q[g], v[g], a[g])
            if self._hybrid_gravity:
                r[g] -= b.gravity_force(q[g], self.g)
        for f in self.forces:
            g = f.gdofs
            Q, _, _ = f.evaluate(q[g], v[g], t, False)
            r[g] -= Q
        phi, jd = self.batch.first_order(t, q)
        if jd.size:
            r += np.bincount(self._jcols, weights=jd * lam[self._jrows], minlength=n)
        return r, phi
