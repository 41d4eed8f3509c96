"""What a compiled model reports about a state: energies, momenta, centre of mass, joint angles,
rates, accelerations, torques and reaction forces, and the constraint violation as a length."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..threads import run_balanced


class Diagnostics:
    """The outputs of a model (see module docstring) from its parts: ``group``, ``shells``,
    ``shell_group``, ``hybrid`` bodies, ``forces``, ``joints`` (revolute), ``angle_constraints``,
    the first-order constraint ``batch``, the ``switches`` and the ``scales``."""

    def __init__(self, n, g, group, shells, shell_group, hybrid, forces, joints, angle_constraints,
                 batch, switches, scales):
        self.n, self.g = n, g
        self.group, self.shells, self.shell_group, self.hybrid = group, shells, shell_group, hybrid
        self.forces, self.joints, self.angle_constraints = forces, joints, angle_constraints
        self.batch, self.switches, self.scales = batch, switches, scales
        self._shell_stack = self._stack_shells() if shells else None
        self._joint_index = {id(j): i for i, j in enumerate(joints)}

    def _stack_shells(self):
        """The ANCF shells' coordinates ``idx``, block-diagonal mass matrix, gravity forces, mass
        rows (:attr:`ShellBody.mass_rows`) and total mass (the stacked shell group's own
        ``idx``, ``M`` and ``fg`` where it exists: the same shells in the same order)."""
        grp = self.shell_group
        if grp is not None:
            idx, M, fg = grp.idx, grp.M, grp.fg
        else:
            idx = np.concatenate([np.arange(sh.sl.start, sh.sl.stop) for sh in self.shells])
            M = sp.block_diag([sh.M for sh in self.shells], format="csr")
            fg = np.concatenate([sh.fg for sh in self.shells])
        W = np.hstack([sh.body.mass_rows for sh in self.shells])
        mass = sum(sh.body.mass_moment(np.zeros(sh.body.n))[0] for sh in self.shells)
        return idx, M, fg, W, mass

    def linear_momentum(self, q, v):
        """Total linear momentum [kg m/s] (without the angular: every co-rotated Newton
        increment asks for it)."""
        P = self.group.momenta(q, v)[0] if self.group is not None else np.zeros(3)
        if self.shells:
            idx, _, _, W, _ = self._shell_stack
            P = P + W @ v[idx]
        for b in self.hybrid:
            P = P + b.momenta(q[b.gdofs], v[b.gdofs])[0]
        return P

    def _strain_energy(self, q) -> float:
        """The ANCF shells' strain energy [J]: stacked, or the shells on the thread pool (they
        are disjoint; the kernel releases the GIL)."""
        if self.shell_group is not None:
            return float(self.shell_group.strain_energies(q).sum())
        U = np.zeros(len(self.shells))

        def strain(i):
            sh = self.shells[i]
            U[i] = sh.body.element.strain_energy(q[sh.sl])
        run_balanced(strain, [sh.body.n for sh in self.shells])
        return float(U.sum())

    def mechanics(self, q, v, t, energy=True, shell_strain_energy=None):
        """``(T, V, P, L, center of mass)`` in one pass: the ANCF shells' ``M v`` once (stacked),
        their strain energy unless given (``shell_strain_energy`` [J], from
        :meth:`ShellGroup.strain_energies_of_states`). ``energy=False``: ``T = V = 0`` (the
        momenta and the centre of mass alone)."""
        T, V = 0.0, 0.0
        if energy and shell_strain_energy is not None:
            V = float(shell_strain_energy)
        elif energy:
            V = self._strain_energy(q)
        P, L, mt, mx = np.zeros(3), np.zeros(3), 0.0, np.zeros(3)
        if self.group is not None:
            rig = self.group.mechanics(q, v, self.g)
            if energy:
                T += rig[0]
                V += rig[1]
            P, L = rig[2:5].copy(), rig[5:8].copy()
            mt += self.group.mass.sum()
            mx += rig[8:11]
        if self.shells:            # all ANCF shells at once (their M, gravity and mass rows stacked)
            idx, M, fg, W, m_s = self._shell_stack
            qs, vs = q[idx], v[idx]
            Mv = M @ vs if self.shell_group is None else self.shell_group.mass_times(vs)
            if energy:
                T += 0.5 * float(vs @ Mv)
                V -= float(qs @ fg)
            P = P + W @ vs
            L = L + _sum_of_cross(qs, Mv)
            mt, mx = mt + m_s, mx + W @ qs
        for b in self.hybrid:
            x, xd = q[b.gdofs], v[b.gdofs]
            m_b, mx_b = b.mass_moment(x)
            if energy:
                T += b.kinetic_energy(x, xd)
                V += b.strain_energy(x) - float(self.g @ mx_b)
            Pb, Lb = b.momenta(x, xd)
            P, L, mt, mx = P + Pb, L + Lb, mt + m_b, mx + mx_b
        if energy:
            for f in self.forces:
                V += f.potential(q[f.gdofs], t)
        return T, V, P, L, (mx / mt if mt > 0 else mx)

    def constraint_violation(self, phi) -> float:
        """Largest constraint residual as a length [m]: dimensionless rows times ``L``."""
        if self.batch.m == 0:
            return 0.0
        w = np.where(self.scales.length_rows, 1.0, self.scales.L)
        e = np.abs(phi) * w
        e[self.switches.inactive_rows()] = 0.0
        return float(e.max())

    def output(self, t, q, v, a, lam, shell_strain_energy=None):
        """The state's mechanics (energies, momenta, centre of mass), joint angles, rates,
        accelerations, torques and forces, and constraint violation; ``shell_strain_energy``:
        the ANCF shells' strain energy at this state if already computed (a batch of outputs)."""
        T, V, P, L, com = self.mechanics(q, v, t, shell_strain_energy=shell_strain_energy)
        nj = len(self.joints)
        ang, rate, acc, tau = np.zeros(nj), np.zeros(nj), np.zeros(nj), np.zeros(nj)
        force = np.zeros((nj, 3))
        revolutes = self.batch.revolutes
        batched = batch_angle_rates(revolutes, q, v, a) if revolutes is not None else {}
        rows_of = self.batch.layout.rows_of
        for i, j in enumerate(self.joints):
            g = j.gdofs
            if id(j) in batched:
                ang[i], rate[i], acc[i] = batched[id(j)]
            elif j.mode == "framed":
                ang[i], rate[i], acc[i] = framed_angle_rates(j, q[g], v[g], a[g])
            else:
                th = j.angle(q[g], True)
                gr = th.jac[0]
                ang[i] = th.val[0]
                rate[i] = gr @ v[g]
                acc[i] = gr @ a[g] + v[g] @ th.hess_or_zero()[0] @ v[g]
            r0 = rows_of(j).row0
            force[i] = lam[r0:r0 + 3]
        jid = self._joint_index
        for f in self.forces:
            if f.joint is not None:
                tau[jid[id(f.joint)]] += f.torque(q[f.gdofs], v[f.gdofs], t)
        for c in self.angle_constraints:
            if self.switches.is_active(c):
                tau[jid[id(c.joint)]] -= lam[rows_of(c).row0]
        phi = self.batch.first_order(t, q)[0].copy()
        return dict(kinetic_energy=T, potential_energy=V, energy=T + V, momentum_linear=P,
                    momentum_angular=L, center_of_mass=com, joint_angle=ang,
                    joint_rate=rate, joint_accel=acc, joint_torque=tau, joint_force=force,
                    constraint_violation=self.constraint_violation(phi))


def _sum_of_cross(x, y):
    """``sum_i x_i x y_i`` of two ``(3 k,)`` vectors of ``k`` stacked 3-vectors, as six strided
    dot products (no ``(k, 3)`` temporary of ``cross(...).sum(0)``)."""
    x0, x1, x2 = x[0::3], x[1::3], x[2::3]
    y0, y1, y2 = y[0::3], y[1::3], y[2::3]
    return np.array([x1 @ y2 - x2 @ y1, x2 @ y0 - x0 @ y2, x0 @ y1 - x1 @ y0])


def batch_angle_rates(batch, q, v, a):
    """:func:`framed_angle_rates` of every joint of a :class:`RevoluteBatch` in three compiled
    calls: ``{id(joint): (angle, rate, acceleration)}``."""
    th, grad = batch.angles(q)
    vl, al = v[batch.idx], a[batch.idx]
    speed = float(np.max(np.abs(vl))) if vl.size else 0.0
    curv = np.zeros(len(th))
    if speed > 0.0:
        eps = 1e-5 / speed
        gp = batch.evaluate(q + eps * v)[3]
        gm = batch.evaluate(q - eps * v)[3]
        curv = np.einsum("ji,ji->j", gp - gm, vl) / (2.0 * eps)
    batch.prepare()
    rate = np.einsum("ji,ji->j", grad, vl)
    acc = np.einsum("ji,ji->j", grad, al) + curv
    return {id(j): (float(th[k]), float(rate[k]), float(acc[k])) for k, j in enumerate(batch.joints)}


def framed_angle_rates(joint, x, v, a):
    """Angle, rate and acceleration of a framed revolute joint from its closed-form first-order
    angle: ``theta'' = grad . a + v^T H v``, the curvature term by a central difference of the
    gradient along ``v`` (the angle is smooth; a step of 1e-5 in the coordinates leaves ~1e-9 of
    it, far below what an output shows), three closed-form gradients instead of the Jet
    Hessians."""
    th = joint.angle(x, False)
    grad = th.jac[0]
    speed = float(np.max(np.abs(v)))
    curv = 0.0
    if speed > 0.0:
        eps = 1e-5 / speed
        _, gp = joint._framed_first(x + eps * v, True)
        _, gm = joint._framed_first(x - eps * v, True)
        curv = float((gp - gm) @ v) / (2.0 * eps)
    return float(th.val[0]), float(grad @ v), float(grad @ a) + curv

