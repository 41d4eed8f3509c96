"""Laminates: ply stacks, A/B/D stiffness, mass moments, ply-wise strain/stress and Tsai-Wu (one concept, the laminate, with its recovery).

Workflow::

    ply = ps.materials.T300_5208
    lam = ps.Laminate([(ply, 0.125e-3, a) for a in np.radians([0, 90, 90, 0])])   # bottom -> top
    abd = lam.abd                                   # (6, 6): [N; M] = abd @ [eps0; kappa]
    s = lam.ply_stresses(eps0, kappa)               # (..., n_ply, 2, 3), fibre frame [Pa]
    F = lam.failure_indices(eps0, kappa)            # (..., n_ply, 2) Tsai-Wu, >= 1 fails

Conventions (classical lamination theory, e.g. Jones, *Mechanics of Composite Materials*,
2nd ed., 1999, ch. 4):

- Plies are listed **bottom to top**: ply 0 is the bottom one (most negative z).  The
  thickness coordinate z runs along the laminate normal from ``-h/2`` (bottom face) to
  ``+h/2`` (top face); the reference (mid) plane is at half the total thickness.
- Voigt order ``[11, 22, 12]`` with engineering shear: membrane strains
  ``eps0 = [eps11, eps22, gamma12]`` (``gamma12 = 2 eps12``) and curvatures
  ``kappa = [kappa11, kappa22, 2 kappa12]``, such that the in-plane strain at height z is
  ``eps(z) = eps0 + z kappa``.  (How kappa relates to the deflection, e.g. the sign of
  ``-w_xx``, is the element's business; here kappa is simply the z-gradient of the strain.)
- Resultants ``N = int sigma dz`` [N/m] and ``M = int sigma z dz`` [N m/m], in the order
  ``[N11, N22, N12, M11, M22, M12]``, so that with ``A = int Qbar dz``,
  ``B = int Qbar z dz``, ``D = int Qbar z^2 dz``::

      [N; M] = [[A, B], [B, D]] @ [eps0; kappa]

- Ply angles [rad] are measured from the laminate's reference x axis to the fibre,
  counter-clockwise about the normal (+z); see :mod:`petalsim.materials`.

Units are SI: thickness and z [m], stiffness A [N/m], B [N], D [N m], stresses [Pa].
"""
from __future__ import annotations

from typing import Iterable

import numpy as np

from .errors import InputError, require_finite, require_positive
from .materials import OrthotropicPly, isotropic_ply, strain_rotation

__all__ = ["Laminate", "tsai_wu_index"]

_FRAMES = ("fibre", "laminate")
_STRENGTH_FIELDS = ("Xt", "Xc", "Yt", "Yc", "S12")


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=float)
    a.setflags(write=False)
    return a


def _tsai_wu_coefficients(ply: OrthotropicPly, where: str) -> np.ndarray:
    """``[F1, F2, F11, F22, F66, F12]`` of a ply [1/Pa, 1/Pa, 1/Pa^2 x 4]."""
    missing = [f for f in _STRENGTH_FIELDS if getattr(ply, f) is None]
    if missing:
        raise InputError(
            f"{where}: ply {ply.name!r} has no strength(s) {', '.join(missing)}; "
            f"Tsai-Wu needs Xt, Xc, Yt, Yc, S12 [Pa]"
        )
    xt, xc, yt, yc, s = (getattr(ply, f) for f in _STRENGTH_FIELDS)
    f11 = 1.0 / (xt * xc)
    f22 = 1.0 / (yt * yc)
    return np.array(
        [1.0 / xt - 1.0 / xc, 1.0 / yt - 1.0 / yc, f11, f22, 1.0 / (s * s), -0.5 * np.sqrt(f11 * f22)]
    )


def _tsai_wu(stress: np.ndarray, c) -> np.ndarray:
    s1, s2, t = stress[..., 0], stress[..., 1], stress[..., 2]
    f1, f2, f11, f22, f66, f12 = c
    return f1 * s1 + f2 * s2 + f11 * s1 * s1 + f22 * s2 * s2 + f66 * t * t + 2.0 * f12 * s1 * s2


def tsai_wu_index(stress_fibre, ply: OrthotropicPly) -> np.ndarray:
    """Tsai-Wu failure index of plane stress states in the fibre frame.

    ::

        F = F1 s1 + F2 s2 + F11 s1^2 + F22 s2^2 + F66 t12^2 + 2 F12 s1 s2
        F1 = 1/Xt - 1/Xc,   F2 = 1/Yt - 1/Yc,   F11 = 1/(Xt Xc),   F22 = 1/(Yt Yc),
        F66 = 1/S12^2,      F12 = -1/2 sqrt(F11 F22)

    with all strengths positive magnitudes (Xc, Yc are compressive strengths, not negative
    numbers).  The interaction term uses Tsai and Hahn's default normalized coefficient
    ``F12* = F12 / sqrt(F11 F22) = -1/2`` (Tsai and Hahn, *Introduction to Composite
    Materials*, 1980).  ``F >= 1`` means failure; ``F`` is not a load factor (the criterion
    is quadratic), so ``F = 0.5`` does not mean a margin of two.

    Parameters
    ----------
    stress_fibre
        ``[s1, s2, t12]`` [Pa] in the fibre frame (1 = fibre, 2 = transverse), shape (..., 3).
    ply
        The ply material; it must carry Xt, Xc, Yt, Yc and S12.

    Returns
    -------
    numpy.ndarray
        Failure index, shape (...) [-].

    Raises
    ------
    InputError
        If the ply lacks a strength, or ``stress_fibre`` does not end in 3 components.

    Examples
    --------
    >>> from petalsim.materials import T300_5208
    >>> float(tsai_wu_index([1500e6, 0.0, 0.0], T300_5208))
    1.0
    """
    c = _tsai_wu_coefficients(ply, "tsai_wu_index")
    s = np.asarray(stress_fibre, dtype=float)
    if s.ndim < 1 or s.shape[-1] != 3:
        raise InputError(f"tsai_wu_index stress_fibre: expected shape (..., 3), got {s.shape}")
    return _tsai_wu(s, c)


class Laminate:
    """A stack of plies, bottom to top, with its classical-lamination-theory properties.

    Parameters
    ----------
    plies
        Iterable of ``(ply, thickness, angle)`` tuples, **bottom ply first**:
        ``ply`` an :class:`~petalsim.materials.OrthotropicPly`, ``thickness`` [m] > 0,
        ``angle`` [rad] of the fibre from the laminate x axis, counter-clockwise about the
        normal.  Ply ``k`` (0-based) occupies ``z_interfaces[k] <= z <= z_interfaces[k+1]``.

    Raises
    ------
    InputError
        One line naming the ply (0-based, 0 = bottom) and field, e.g.
        ``laminate ply 2 (0 = bottom) thickness: must be > 0, got -1.0``.

    Notes
    -----
    See the module docstring for the sign and Voigt conventions of ``abd``.  All arrays
    returned by properties are read-only views of data computed once at construction.

    Examples
    --------
    >>> from petalsim.materials import T300_5208
    >>> lam = Laminate([(T300_5208, 0.125e-3, a) for a in np.radians([0, 90, 90, 0])])
    >>> lam                           # the repr shows the angles in degrees
    Laminate([0/90/90/0] deg of T300/5208, h = 0.5 mm)
    >>> (lam.A / 1e6).round(2)        # [MN/m]
    array([[48.04,  1.45,  0.  ],
           [ 1.45, 48.04,  0.  ],
           [ 0.  ,  0.  ,  3.58]])
    >>> bool(np.allclose(lam.B, 0.0, atol=1e-6))    # symmetric: no coupling (B ~ 1e4 N)
    True
    """

    def __init__(self, plies: Iterable[tuple[OrthotropicPly, float, float]]):
        try:
            items = list(plies)
        except TypeError:
            raise InputError(
                f"laminate plies: expected a list of (ply, thickness [m], angle [rad]) tuples, "
                f"got {type(plies).__name__}"
            ) from None
        if not items:
            raise InputError("laminate plies: need at least one ply, got an empty stack")
        stack = []
        for k, item in enumerate(items):
            where = f"laminate ply {k} (0 = bottom)"
            if not (isinstance(item, (tuple, list)) and len(item) == 3):
                raise InputError(
                    f"{where}: expected a (ply, thickness [m], angle [rad]) tuple, got {item!r}"
                )
            ply, t, angle = item
            if not isinstance(ply, OrthotropicPly):
                raise InputError(
                    f"{where} ply: expected an OrthotropicPly, got {type(ply).__name__}"
                )
            t = require_positive(f"{where} thickness", t)
            angle = require_finite(f"{where} angle", angle)
            stack.append((ply, t, angle))
        self._plies = tuple(stack)

        t = np.array([p[1] for p in stack])
        h = float(t.sum())
        z = np.concatenate([[0.0], np.cumsum(t)]) - 0.5 * h
        z[-1] = 0.5 * h  # exact top face despite round-off in the cumulative sum
        rho = np.array([p[0].density for p in stack])
        dz1, dz2, dz3 = np.diff(z), np.diff(z**2) / 2.0, np.diff(z**3) / 3.0
        te = strain_rotation(np.array([p[2] for p in stack]))
        q = np.stack([p[0].reduced_stiffness() for p in stack])
        qbar = np.einsum("kli,klm,kmj->kij", te, q, te)
        a = np.einsum("k,kij->ij", dz1, qbar)
        b = np.einsum("k,kij->ij", dz2, qbar)
        d = np.einsum("k,kij->ij", dz3, qbar)

        self._h = h
        self._t = _readonly(t)
        self._angles = _readonly([p[2] for p in stack])
        self._z = _readonly(z)
        self._z_faces = _readonly(np.stack([z[:-1], z[1:]], axis=-1))
        self._te = _readonly(te)
        self._q = _readonly(q)
        self._qbar = _readonly(qbar)
        self._a, self._b, self._d = _readonly(a), _readonly(b), _readonly(d)
        self._abd = _readonly(np.block([[a, b], [b, d]]))
        self._rho0 = float(rho @ dz1)
        self._rho1 = float(rho @ dz2)
        self._rho2 = float(rho @ dz3)

    @classmethod
    def isotropic(
        cls, E: float, nu: float, density: float, thickness: float, name: str = "isotropic"
    ) -> Laminate:
        """A single ply of isotropic material (see :func:`petalsim.materials.isotropic_ply`).

        Parameters
        ----------
        E
            Young's modulus [Pa].
        nu
            Poisson ratio [-], in (-1, 0.5).
        density
            Mass density [kg/m^3].
        thickness
            Shell thickness [m].
        name
            Material label.

        Returns
        -------
        Laminate
            With ``A = E h/(1-nu^2) [[1, nu, 0], [nu, 1, 0], [0, 0, (1-nu)/2]]``, ``B = 0``
            and ``D = A h^2 / 12``.

        Examples
        --------
        >>> lam = Laminate.isotropic(70e9, 0.33, 2700.0, 1e-3)
        >>> round(float(lam.D[0, 0]), 3)      # E h^3 / (12 (1 - nu^2)) [N m]
        6.546
        """
        return cls([(isotropic_ply(E, nu, density, name=name), thickness, 0.0)])

    # ---- stack description ----------------------------------------------------------------
    @property
    def plies(self) -> tuple[tuple[OrthotropicPly, float, float], ...]:
        """The validated ``(ply, thickness [m], angle [rad])`` tuples, bottom to top."""
        return self._plies

    @property
    def n_ply(self) -> int:
        """Number of plies."""
        return len(self._plies)

    @property
    def thickness(self) -> float:
        """Total thickness ``h`` [m]."""
        return self._h

    @property
    def ply_thicknesses(self) -> np.ndarray:
        """Ply thicknesses (n_ply,) [m], bottom to top."""
        return self._t

    @property
    def angles(self) -> np.ndarray:
        """Ply angles (n_ply,) [rad], bottom to top."""
        return self._angles

    @property
    def z_interfaces(self) -> np.ndarray:
        """Ply interface heights (n_ply + 1,) [m], from ``-h/2`` (bottom) to ``+h/2`` (top)."""
        return self._z

    @property
    def z_faces(self) -> np.ndarray:
        """Bottom and top height of each ply (n_ply, 2) [m]: the z of ply-wise recovery."""
        return self._z_faces

    # ---- mass ----------------------------------------------------------------------------
    @property
    def areal_density(self) -> float:
        """Mass per unit area ``sum_k rho_k t_k`` [kg/m^2]."""
        return self._rho0

    @property
    def first_moment_density(self) -> float:
        """First mass moment about the mid-plane per unit area, ``int rho z dz`` [kg/m].

        Zero for a stack whose density is symmetric about the mid-plane.
        """
        return self._rho1

    @property
    def rotary_inertia_density(self) -> float:
        """Second mass moment about the mid-plane per unit area, ``int rho z^2 dz`` [kg]."""
        return self._rho2

    # ---- stiffness -----------------------------------------------------------------------
    @property
    def ply_Q(self) -> np.ndarray:
        """Reduced stiffness of each ply in its fibre frame (n_ply, 3, 3) [Pa]."""
        return self._q

    @property
    def ply_Qbar(self) -> np.ndarray:
        """Transformed reduced stiffness of each ply, laminate frame (n_ply, 3, 3) [Pa]."""
        return self._qbar

    @property
    def A(self) -> np.ndarray:
        """Extensional stiffness ``sum_k Qbar_k (z_{k+1} - z_k)`` (3, 3) [N/m]."""
        return self._a

    @property
    def B(self) -> np.ndarray:
        """Coupling stiffness ``1/2 sum_k Qbar_k (z_{k+1}^2 - z_k^2)`` (3, 3) [N]."""
        return self._b

    @property
    def D(self) -> np.ndarray:
        """Bending stiffness ``1/3 sum_k Qbar_k (z_{k+1}^3 - z_k^3)`` (3, 3) [N m]."""
        return self._d

    @property
    def abd(self) -> np.ndarray:
        """``[[A, B], [B, D]]`` (6, 6).

        ``[N11, N22, N12, M11, M22, M12] = abd @ [eps11, eps22, gamma12, kappa11, kappa22,
        2 kappa12]`` with ``eps(z) = eps0 + z kappa``, ``N = int sigma dz``,
        ``M = int sigma z dz``.
        """
        return self._abd

    # ---- ply-wise recovery ---------------------------------------------------------------
    def _strains_laminate(self, eps0, kappa) -> np.ndarray:
        e0 = np.asarray(eps0, dtype=float)
        k = np.asarray(kappa, dtype=float)
        for name, v in (("eps0", e0), ("kappa", k)):
            if v.ndim < 1 or v.shape[-1] != 3:
                raise InputError(f"laminate {name}: expected shape (..., 3), got {v.shape}")
        try:
            e0, k = np.broadcast_arrays(e0, k)
        except ValueError:
            raise InputError(
                f"laminate eps0/kappa: shapes {e0.shape} and {k.shape} do not broadcast"
            ) from None
        # (..., 1, 1, 3) + (n_ply, 2, 1) * (..., 1, 1, 3) -> (..., n_ply, 2, 3)
        return e0[..., None, None, :] + self._z_faces[..., None] * k[..., None, None, :]

    @staticmethod
    def _check_frame(frame: str) -> None:
        if frame not in _FRAMES:
            raise InputError(f"laminate frame: must be one of {_FRAMES}, got {frame!r}")

    def ply_strains(self, eps0, kappa, *, frame: str = "fibre") -> np.ndarray:
        """In-plane strains at the bottom and top face of every ply.

        ``eps(z) = eps0 + z kappa`` at ``z = z_faces[k, 0]`` (bottom) and ``z_faces[k, 1]``
        (top) of ply ``k``; in the fibre frame ``eps' = T_e(theta_k) eps`` (see
        :func:`petalsim.materials.strain_rotation`).

        Parameters
        ----------
        eps0
            Mid-plane strains ``[eps11, eps22, gamma12]`` [-], laminate frame, shape (..., 3).
        kappa
            Curvatures ``[kappa11, kappa22, 2 kappa12]`` [1/m], laminate frame, shape (..., 3);
            must broadcast against ``eps0``.
        frame
            ``"fibre"`` (default): ``[e1, e2, gamma12]`` along/across each ply's fibre;
            ``"laminate"``: ``[eps11, eps22, gamma12]`` in the laminate axes.

        Returns
        -------
        numpy.ndarray
            Shape (..., n_ply, 2, 3) [-]; axis -2 is (bottom, top) of the ply, shear is
            engineering (``gamma = 2 eps12``).

        Examples
        --------
        >>> from petalsim.materials import T300_5208
        >>> lam = Laminate([(T300_5208, 1e-3, 0.0), (T300_5208, 1e-3, np.pi / 2)])
        >>> lam.ply_strains([1e-3, 0.0, 0.0], [0.0, 0.0, 0.0])[1, 0]    # 90-degree ply, bottom
        array([0.   , 0.001, 0.   ])
        """
        self._check_frame(frame)
        e = self._strains_laminate(eps0, kappa)
        if frame == "laminate":
            return e
        return np.einsum("kij,...kpj->...kpi", self._te, e)

    def ply_stresses(self, eps0, kappa, *, frame: str = "fibre") -> np.ndarray:
        """In-plane (plane-stress) stresses at the bottom and top face of every ply.

        ``sigma = Qbar_k eps(z)`` in the laminate frame, ``sigma' = Q_k eps'(z)`` in the fibre
        frame (the same state: ``sigma = T_e^T sigma'``).

        Parameters
        ----------
        eps0, kappa
            As in :meth:`ply_strains`, shape (..., 3) each, laminate frame.
        frame
            ``"fibre"`` (default): ``[s1, s2, t12]``; ``"laminate"``: ``[s11, s22, s12]``.

        Returns
        -------
        numpy.ndarray
            Shape (..., n_ply, 2, 3) [Pa]; axis -2 is (bottom, top) of the ply.

        Examples
        --------
        >>> from petalsim.materials import T300_5208
        >>> lam = Laminate([(T300_5208, 1e-3, 0.0), (T300_5208, 1e-3, np.pi / 2)])
        >>> s = lam.ply_stresses([1e-3, 0.0, 0.0], [0.0, 0.0, 0.0])
        >>> (s[0, 0] / 1e6).round(2)      # 0-degree ply: s1 = Q11 e, s2 = Q12 e [MPa]
        array([181.81,   2.9 ,   0.  ])
        """
        self._check_frame(frame)
        e = self._strains_laminate(eps0, kappa)
        if frame == "laminate":
            return np.einsum("kij,...kpj->...kpi", self._qbar, e)
        ef = np.einsum("kij,...kpj->...kpi", self._te, e)
        return np.einsum("kij,...kpj->...kpi", self._q, ef)

    def failure_indices(self, eps0, kappa) -> np.ndarray:
        """Tsai-Wu index (see :func:`tsai_wu_index`) at the bottom and top face of every ply.

        Parameters
        ----------
        eps0, kappa
            As in :meth:`ply_strains`, shape (..., 3) each, laminate frame.

        Returns
        -------
        numpy.ndarray
            Shape (..., n_ply, 2) [-]; ``>= 1`` means the ply fails there.

        Raises
        ------
        InputError
            If a ply's material lacks a strength.

        Examples
        --------
        >>> from petalsim.materials import T300_5208
        >>> lam = Laminate([(T300_5208, 1e-3, 0.0)])
        >>> lam.failure_indices([1500e6 / lam.ply_Q[0, 0, 0], 0.0, 0.0], [0.0, 0.0, 0.0]).shape
        (1, 2)
        """
        coeffs = np.stack(
            [
                _tsai_wu_coefficients(p[0], f"laminate ply {k} (0 = bottom) strengths")
                for k, p in enumerate(self._plies)
            ],
            axis=-1,
        )  # (6, n_ply)
        s = self.ply_stresses(eps0, kappa, frame="fibre")
        return _tsai_wu(s, coeffs[:, :, None])

    def __repr__(self) -> str:
        names = sorted({p[0].name for p in self._plies})
        angles = "/".join(f"{a:g}" for a in np.degrees(self._angles))
        return f"Laminate([{angles}] deg of {', '.join(names)}, h = {self._h * 1e3:g} mm)"
