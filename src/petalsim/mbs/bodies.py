"""Bodies of a multibody system: ground, rigid bodies (Euler parameters) and ANCF shells.

Rigid bodies use 7 coordinates, the centre-of-mass position ``r`` [m] (global) and the Euler
parameters ``p`` (scalar first, see :mod:`petalsim.mbs.rotation`), with the normalization
constraint ``(p.p - 1)/2 = 0`` added by the system. All coordinates of all bodies then live in
one vector space, as the index-3 generalized-alpha scheme (Arnold and Bruls 2007) assumes.
The kinetic energy ``T = 1/2 m r'.r' + 2 p'^T G^T J' G p'`` gives (Nikravesh 1988 ch. 6) the exact,
configuration-dependent mass matrix ``M_pp = 4 G^T J' G``; the quadratic-velocity term is
written in the Newton-Euler form ``2 G^T (w' x J' w')`` (see :meth:`RigidGroup.inertial_force`).
``M_pp`` is singular along ``p``; that direction is fixed by the normalization constraint.

All rigid bodies are evaluated together (arrays over bodies), so there is no per-body Python
loop in a Newton iteration.
"""
from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.sparse as sp

from ..errors import InputError, require_positive
from ._rigid_numba import rigid_mechanics, rigid_residual
from .rotation import (_TA16, TG, E_matrix, G_matrix, GT_hat, quaternion_from_matrix, rotation_matrix,
                       skew, cross)


def _vec3(name: str, value) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a 3-vector, got {value!r}") from None
    if a.shape != (3,):
        raise InputError(f"{name}: expected a 3-vector, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name}: must be finite, got {value!r}")
    return a


def check_inertia(name: str, inertia) -> np.ndarray:
    """Validate a body inertia tensor ``(3, 3)`` [kg m^2]: symmetric, SPD, triangle inequality."""
    try:
        J = np.asarray(inertia, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a 3x3 matrix, got {inertia!r}") from None
    if J.shape == (3,):
        J = np.diag(J)
    if J.shape != (3, 3) or not np.all(np.isfinite(J)):
        raise InputError(f"{name}: expected a finite 3x3 matrix (or 3 principal moments), got shape {J.shape}")
    scale = np.abs(J).max()
    if scale == 0 or np.abs(J - J.T).max() > 1e-10 * scale:
        raise InputError(f"{name}: must be symmetric (and non-zero), got {J.tolist()}")
    J = 0.5 * (J + J.T)
    ev = np.linalg.eigvalsh(J)
    if ev[0] <= 1e-14 * scale:
        raise InputError(f"{name}: must be positive definite, got principal moments {ev.tolist()}")
    if ev[0] + ev[1] < ev[2] * (1.0 - 1e-10):
        raise InputError(f"{name}: principal moments {ev.tolist()} break the triangle inequality "
                         "I1 + I2 >= I3 (no physical mass distribution has them)")
    return J


def check_orientation(name: str, orientation) -> np.ndarray:
    """Unit Euler parameters from a rotation matrix ``(3, 3)`` or Euler parameters ``(4,)``."""
    if orientation is None:
        return np.array([1.0, 0.0, 0.0, 0.0])
    a = np.asarray(orientation, dtype=float)
    if a.shape == (4,):
        nrm = np.linalg.norm(a)
        if not np.isfinite(nrm) or nrm < 1e-12:
            raise InputError(f"{name}: Euler parameters must be finite and non-zero, got {a.tolist()}")
        return a / nrm
    if a.shape == (3, 3):
        if not np.all(np.isfinite(a)) or np.abs(a @ a.T - np.eye(3)).max() > 1e-9 or np.linalg.det(a) < 0:
            raise InputError(f"{name}: must be a proper rotation matrix (orthonormal, det +1)")
        return quaternion_from_matrix(a)
    raise InputError(f"{name}: expected a 3x3 rotation matrix or 4 Euler parameters, got shape {a.shape}")


class Ground:
    """The fixed global frame: no coordinates."""

    kind = "ground"
    n = 0

    def __init__(self, name: str = "ground"):
        self.name = name
        self.offset = 0


class RigidBody:
    """Rigid body: mass [kg], inertia ``J' (3, 3)`` about the centre of mass in body axes [kg m^2].

    Coordinates ``(r, p)``: centre of mass [m] (global) and Euler parameters.
    """

    kind = "rigid"
    n = 7

    def __init__(self, name, mass, inertia, position, orientation=None, velocity=(0.0, 0.0, 0.0),
                 angular_velocity=(0.0, 0.0, 0.0)):
        self.name = name
        self.mass = require_positive("mass", mass)
        self.inertia = check_inertia("inertia", inertia)
        self.r0 = _vec3("position", position)
        self.p0 = check_orientation("orientation", orientation)
        self.v0 = _vec3("velocity", velocity)
        w = _vec3("angular_velocity", angular_velocity)
        self.pd0 = 0.5 * E_matrix(self.p0).T @ w
        self.offset = -1

    @property
    def A0(self) -> np.ndarray:
        return rotation_matrix(self.p0)

    def q0(self) -> np.ndarray:
        return np.concatenate([self.r0, self.p0])

    def qd0(self) -> np.ndarray:
        return np.concatenate([self.v0, self.pd0])

    def dofs(self) -> np.ndarray:
        return self.offset + np.arange(7)


class ShellBody:
    """ANCF shell body built on an element set (e.g. ``petalsim.elements.kirchhoff.KirchhoffShell``).

    Uses from the element set: ``n_dof``, ``q_ref``, ``mass_matrix`` (constant sparse),
    ``internal_force(q[, v, beta])``, ``internal_force_and_tangent(q)``, ``strain_energy(q)``,
    ``node_position_dofs(nodes)`` and ``mesh``. Structural damping is Kelvin-Voigt,
    ``f_d = damping * K_mat(q) q'`` with ``damping`` = beta [s] and ``K_mat`` the material part of
    the tangent: the resultants of the exact strain rates, zero for every rigid motion (stressed
    or not), so linear and angular momentum are conserved; for small vibrations about the
    reference it is stiffness-proportional (modal damping ratio ``beta omega / 2``). The iteration
    matrix takes ``C_t = damping K``.
    """

    kind = "shell"

    def __init__(self, name, element, q0=None, qdot0=None, damping=0.0):
        for attr in ("n_dof", "q_ref", "mass_matrix", "internal_force", "internal_force_and_tangent",
                     "strain_energy", "node_position_dofs", "mesh"):
            if not hasattr(element, attr):
                raise InputError(f"element_set: has no attribute {attr!r} (expected the interface of "
                                 "petalsim.elements.kirchhoff.KirchhoffShell)")
        self.name = name
        self.element = element
        self.n = int(element.n_dof)
        if self.n % 9 != 0:
            raise InputError(f"element_set.n_dof: must be 9 per node, got {self.n}")
        self.n_nodes = self.n // 9
        self.q_ref = np.asarray(element.q_ref, dtype=float).copy()
        self.q_init = self.q_ref.copy() if q0 is None else np.asarray(q0, dtype=float).copy()
        if self.q_init.shape != (self.n,) or not np.all(np.isfinite(self.q_init)):
            raise InputError(f"q0: expected a finite vector of shape ({self.n},)")
        self.qd_init = np.zeros(self.n) if qdot0 is None else np.asarray(qdot0, dtype=float).copy()
        if self.qd_init.shape != (self.n,) or not np.all(np.isfinite(self.qd_init)):
            raise InputError(f"qdot0: expected a finite vector of shape ({self.n},)")
        self.damping = require_positive("damping", damping, allow_zero=True)
        M = sp.csr_matrix(element.mass_matrix, dtype=float)
        if M.shape != (self.n, self.n):
            raise InputError(f"element_set.mass_matrix: expected shape ({self.n}, {self.n}), got {M.shape}")
        M.sum_duplicates()
        M.sort_indices()
        self.M = M
        pos = np.asarray(element.node_position_dofs(np.arange(self.n_nodes)), dtype=np.int64)
        self.position_dofs = pos.reshape(-1, 3)          # (n_nodes, 3)
        self.is_position = np.zeros(self.n, dtype=bool)
        self.is_position[pos.ravel()] = True
        self.offset = -1

    @property
    def mesh(self):
        return self.element.mesh

    def dofs(self) -> np.ndarray:
        return self.offset + np.arange(self.n)

    def gravity_vector(self, g: np.ndarray) -> np.ndarray:
        """``G (n,)``: ``g`` on every position block, 0 on gradients; ``f_g = M G`` is exact."""
        G = np.zeros(self.n)
        G[self.position_dofs] = g
        return G

    # momenta (ANCF: M = Mhat kron I3, so the coefficient vectors c_k carry them exactly)
    @cached_property
    def mass_rows(self) -> np.ndarray:
        """``W (3, n)``: the sums of the constant ``M``'s position rows per component, so that
        ``W qd`` is the linear momentum [kg m/s] and ``W q`` the first mass moment [kg m]
        (3 dot products instead of ``M qd``)."""
        pos = np.asarray(self.position_dofs)
        return np.stack([np.asarray(self.M[pos[:, k]].sum(axis=0)).ravel() for k in range(3)])

    def linear_momentum(self, qd: np.ndarray) -> np.ndarray:
        return self.mass_rows @ qd

    def angular_momentum(self, q: np.ndarray, qd: np.ndarray, Mv: np.ndarray | None = None) -> np.ndarray:
        """About the origin [kg m^2/s]; ``Mv`` = ``M qd`` if already computed."""
        Mv = (self.M @ qd if Mv is None else Mv).reshape(-1, 3)
        return cross(q.reshape(-1, 3), Mv).sum(axis=0)

    def mass_moment(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """Total mass [kg] and first mass moment ``sum m x`` [kg m] (from ``M``'s position rows)."""
        W = self.mass_rows
        return float(W[0, np.asarray(self.position_dofs)[:, 0]].sum()), W @ q


class RigidGroup:
    """All rigid bodies of a system, evaluated together.

    Arrays over bodies: ``mass (nb,)``, ``J (nb, 3, 3)``, ``idx (nb, 7)`` global coordinates.
    """

    def __init__(self, bodies: list[RigidBody]):
        self.bodies = bodies
        self.nb = len(bodies)
        self.mass = np.array([b.mass for b in bodies], dtype=float)
        self.J = np.array([b.inertia for b in bodies], dtype=float).reshape(-1, 3, 3)
        self.idx = np.array([b.dofs() for b in bodies], dtype=np.int64).reshape(-1, 7)
        self.ir = self.idx[:, :3]
        self.ip = self.idx[:, 3:]

    def split(self, x):
        return x[self.ir], x[self.ip]

    def inertial_force(self, q, v, a) -> np.ndarray:
        """``M(q) a + (quadratic velocity terms)``, per body ``(nb, 7)``.

        Rotational rows: ``4 G^T J' G p'' + 2 G^T (w' x J' w')`` with ``w' = 2 G p'`` (Euler's
        equations premultiplied by ``2 G^T``; Nikravesh 1988, eq. 6.101 up to a term along ``p``
        that only changes the normalization multiplier). Unlike the Lagrangian form
        ``8 G(p')^T J' G p'`` it does not depend on the component of ``p'`` along ``p``, which
        the index-3 scheme leaves free (undamped for rho_inf = 1); that component would
        otherwise act as a spurious torque.
        """
        p, pd, rdd, pdd = q[self.ip], v[self.ip], a[self.ir], a[self.ip]
        G = G_matrix(p)
        wb = 2.0 * np.einsum("bij,bj->bi", G, pd)               # body angular velocity
        Jw = np.einsum("bij,bj->bi", self.J, wb)
        JGa = np.einsum("bij,bjk,bk->bi", self.J, G, pdd)
        gyro = cross(wb, Jw)
        out = np.empty((self.nb, 7))
        out[:, :3] = self.mass[:, None] * rdd
        out[:, 3:] = np.einsum("bji,bj->bi", G, 4.0 * JGa + 2.0 * gyro)
        return out

    def add_residual(self, q, v, a, g, r):
        """``r[idx] = M(q) a + (quadratic velocity terms) - f_g`` (:meth:`inertial_force` less the
        weight ``m g``) in one compiled pass; ``r``'s rows of the bodies are overwritten."""
        rigid_residual(q, v, a, self.ir, self.ip, self.mass, self.J, TG, np.asarray(g, float), r)

    def mechanics(self, q, v, g) -> np.ndarray:
        """``(11,)``: kinetic energy [J], gravity potential ``-sum m g.r`` [J], linear momentum
        (3) [kg m/s], angular momentum about the origin (3) [kg m^2/s] and first mass moment
        (3) [kg m] of all bodies (:meth:`kinetic_energy`, :meth:`momenta`) in one compiled pass."""
        out = np.empty(11)
        rigid_mechanics(q, v, self.ir, self.ip, self.mass, self.J, TG, _TA16, np.asarray(g, float), out)
        return out

    def mass_blocks(self, q) -> np.ndarray:
        p = q[self.ip]
        G = G_matrix(p)
        out = np.zeros((self.nb, 7, 7))
        out[:, 0, 0] = out[:, 1, 1] = out[:, 2, 2] = self.mass
        out[:, 3:, 3:] = 4.0 * np.einsum("bji,bjk,bkl->bil", G, self.J, G)
        return out

    def iteration_blocks(self, q, v, a, c_m, c_c, c_k) -> np.ndarray:
        """``c_m M + c_c C_t + c_k K_t`` of the inertial terms, per body ``(nb, 7, 7)``."""
        p, pd, pdd = q[self.ip], v[self.ip], a[self.ip]
        G, Gd, Ga = G_matrix(p), G_matrix(pd), G_matrix(pdd)
        JG = np.einsum("bij,bjk->bik", self.J, G)
        wb = 2.0 * np.einsum("bij,bj->bi", G, pd)
        Jw = np.einsum("bij,bj->bi", self.J, wb)
        JGa = np.einsum("bij,bj->bi", JG, pdd)
        gyro = cross(wb, Jw)
        D = np.einsum("bij,bjk->bik", skew(wb), self.J) - skew(Jw)      # d(w x Jw)/dw
        GtD = np.einsum("bji,bjk->bik", G, D)
        Mpp = 4.0 * np.einsum("bji,bjk->bik", G, JG)
        Kpp = (4.0 * GT_hat(JGa) - 4.0 * np.einsum("bji,bjk,bkl->bil", G, self.J, Ga)
               + 2.0 * GT_hat(gyro) - 4.0 * np.einsum("bij,bjk->bik", GtD, Gd))
        Cpp = 4.0 * np.einsum("bij,bjk->bik", GtD, G)
        out = np.zeros((self.nb, 7, 7))
        out[:, 0, 0] = out[:, 1, 1] = out[:, 2, 2] = c_m * self.mass
        out[:, 3:, 3:] = c_m * Mpp + c_c * Cpp + c_k * Kpp
        return out

    def kinetic_energy(self, q, v) -> float:
        p, pd, rd = q[self.ip], v[self.ip], v[self.ir]
        w = np.einsum("bij,bj->bi", G_matrix(p), pd)
        return float(0.5 * np.sum(self.mass * np.sum(rd * rd, axis=1))
                     + 2.0 * np.einsum("bi,bij,bj->", w, self.J, w))

    def angular_velocity(self, q, v) -> np.ndarray:
        """Global angular velocities ``(nb, 3)`` [rad/s]."""
        return 2.0 * np.einsum("bij,bj->bi", E_matrix(q[self.ip]), v[self.ip])

    def momenta(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        """Linear and angular momentum (about the origin) summed over rigid bodies."""
        r, p, rd, pd = q[self.ir], q[self.ip], v[self.ir], v[self.ip]
        P = self.mass[:, None] * rd
        wb = 2.0 * np.einsum("bij,bj->bi", G_matrix(p), pd)    # body angular velocity
        A = rotation_matrix(p)
        L = cross(r, P) + np.einsum("bij,bjk,bk->bi", A, self.J, wb)
        return P.sum(axis=0), L.sum(axis=0)
