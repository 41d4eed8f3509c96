"""Euler parameters (unit quaternions) as rigid-body rotation coordinates.

Convention: ``p = (e0, e1, e2, e3)`` with scalar part first; a body vector ``s'`` maps to the
global frame as ``s = A(p) s'``. Every map here is written as a *homogeneous* polynomial of
``p`` so that all first and second derivatives are exact and constant-pattern:

- ``A(p) = (e0^2 - e.e) I + 2 e e^T + 2 e0 [e]x``  (quadratic; the rotation matrix on |p| = 1,
  |p|^2 times it otherwise). Stored as ``A(p) = sum_jk p_j p_k TA[j, k]`` with ``TA (4, 4, 3, 3)``.
- ``G(p) = [-e, e0 I - [e]x]`` and ``E(p) = [-e, e0 I + [e]x]`` (linear, ``(3, 4)``); the body and
  global angular velocities are ``w' = 2 G(p) p'`` and ``w = 2 E(p) p'``; ``A = E G^T``.

References: Nikravesh, *Computer-Aided Analysis of Mechanical Systems* (1988), ch. 6;
Shabana, *Dynamics of Multibody Systems* (3rd ed.), ch. 2.
"""
from __future__ import annotations

import numpy as np

_EPS3 = np.zeros((3, 3, 3))
_EPS3[0, 1, 2] = _EPS3[1, 2, 0] = _EPS3[2, 0, 1] = 1.0
_EPS3[0, 2, 1] = _EPS3[2, 1, 0] = _EPS3[1, 0, 2] = -1.0
EPS3 = _EPS3  #: Levi-Civita tensor ``(3, 3, 3)``


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` for ``(..., 3)`` arrays (without ``np.cross``'s argument handling, which dominates on small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrix ``[v]x`` of ``v (..., 3)`` -> ``(..., 3, 3)``."""
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def _A_quadratic(p: np.ndarray) -> np.ndarray:
    e0, e = p[0], p[1:]
    return (e0 * e0 - e @ e) * np.eye(3) + 2.0 * np.outer(e, e) + 2.0 * e0 * skew(e)


def _build_TA() -> np.ndarray:
    unit = np.eye(4)
    T = np.zeros((4, 4, 3, 3))
    for j in range(4):
        T[j, j] = _A_quadratic(unit[j])
    for j in range(4):
        for k in range(j + 1, 4):
            T[j, k] = T[k, j] = 0.5 * (_A_quadratic(unit[j] + unit[k]) - T[j, j] - T[k, k])
    return T


TA = _build_TA()  #: ``A(p) = einsum('j,k,jkab->ab', p, p, TA)``; symmetric in (j, k)


def _build_lin(sign: float) -> np.ndarray:
    # G(p) = sum_j p_j TG[j] (sign -1), E(p) = sum_j p_j TE[j] (sign +1); (4, 3, 4)
    T = np.zeros((4, 3, 4))
    for j in range(4):
        p = np.eye(4)[j]
        e0, e = p[0], p[1:]
        M = np.zeros((3, 4))
        M[:, 0] = -e
        M[:, 1:] = e0 * np.eye(3) + sign * skew(e)
        T[j] = M
    return T


TG = _build_lin(-1.0)  #: ``G(p) = einsum('j,jab->ab', p, TG)``
TE = _build_lin(+1.0)  #: ``E(p) = einsum('j,jab->ab', p, TE)``


_TA16 = np.ascontiguousarray(TA.reshape(16, 9))


def rotation_matrix(p: np.ndarray) -> np.ndarray:
    """``A(p)`` for ``p (..., 4)`` -> ``(..., 3, 3)`` (homogeneous quadratic form; one matrix
    product over ``p_j p_k``: the einsum of the definition costs more than the arithmetic)."""
    p = np.asarray(p, dtype=float)
    pp = (p[..., :, None] * p[..., None, :]).reshape(p.shape[:-1] + (16,))
    return (pp @ _TA16).reshape(p.shape[:-1] + (3, 3))


def G_matrix(p: np.ndarray) -> np.ndarray:
    """``G(p) (..., 3, 4)``: body angular velocity ``w' = 2 G(p) p'``."""
    return np.einsum("...j,jab->...ab", p, TG)


def E_matrix(p: np.ndarray) -> np.ndarray:
    """``E(p) (..., 3, 4)``: global angular velocity ``w = 2 E(p) p'``."""
    return np.einsum("...j,jab->...ab", p, TE)


def GT_hat(y: np.ndarray) -> np.ndarray:
    """The ``(..., 4, 4)`` matrix with ``G(p)^T y = GT_hat(y) p`` for any ``p``."""
    return np.einsum("jab,...a->...bj", TG, y)


def ET_hat(y: np.ndarray) -> np.ndarray:
    """The ``(..., 4, 4)`` matrix with ``E(p)^T y = ET_hat(y) p`` for any ``p``."""
    return np.einsum("jab,...a->...bj", TE, y)


def rotate_jacobian(p: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``d(A(p) s)/dp`` for ``p (..., 4)``, ``s (..., 3)`` -> ``(..., 3, 4)``."""
    return 2.0 * np.einsum("jkab,...k,...b->...aj", TA, p, s)


def rotate_hessian(mu: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``d^2(mu . A(p) s)/dp^2`` (constant in p) for ``mu, s (..., 3)`` -> ``(..., 4, 4)``."""
    return 2.0 * np.einsum("jkab,...a,...b->...jk", TA, mu, s)


def rotate_hessian_tensor(s: np.ndarray) -> np.ndarray:
    """``d^2(A(p) s)/dp^2`` per component, ``s (3,)`` -> ``(3, 4, 4)``."""
    return 2.0 * np.einsum("jkab,b->ajk", TA, s)


def quaternion_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit Euler parameters ``(e0, e1, e2, e3)`` (e0 >= 0) of a rotation matrix ``R (3, 3)``."""
    R = np.asarray(R, dtype=float)
    tr = np.trace(R)
    cand = np.array([1.0 + tr, 1.0 + 2 * R[0, 0] - tr, 1.0 + 2 * R[1, 1] - tr, 1.0 + 2 * R[2, 2] - tr])
    i = int(np.argmax(cand))
    p = np.empty(4)
    p[i] = 0.5 * np.sqrt(cand[i])
    f = 0.25 / p[i]
    if i == 0:
        p[1], p[2], p[3] = (R[2, 1] - R[1, 2]) * f, (R[0, 2] - R[2, 0]) * f, (R[1, 0] - R[0, 1]) * f
    elif i == 1:
        p[0], p[2], p[3] = (R[2, 1] - R[1, 2]) * f, (R[0, 1] + R[1, 0]) * f, (R[0, 2] + R[2, 0]) * f
    elif i == 2:
        p[0], p[1], p[3] = (R[0, 2] - R[2, 0]) * f, (R[0, 1] + R[1, 0]) * f, (R[1, 2] + R[2, 1]) * f
    else:
        p[0], p[1], p[2] = (R[1, 0] - R[0, 1]) * f, (R[0, 2] + R[2, 0]) * f, (R[1, 2] + R[2, 1]) * f
    if p[0] < 0:
        p = -p
    return p / np.linalg.norm(p)


def quaternion_from_axis_angle(axis, angle: float) -> np.ndarray:
    """Euler parameters of a rotation by ``angle`` [rad] about the unit vector ``axis``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return np.concatenate([[np.cos(0.5 * angle)], np.sin(0.5 * angle) * a])


def quaternion_left(p: np.ndarray) -> np.ndarray:
    """``L(p) (4, 4)`` with ``p * q = L(p) q`` (Hamilton product, scalar first)."""
    e0, e = p[0], p[1:]
    L = np.empty((4, 4))
    L[0, 0], L[0, 1:] = e0, -e
    L[1:, 0], L[1:, 1:] = e, e0 * np.eye(3) + skew(e)
    return L


def quaternion_conjugate(p: np.ndarray) -> np.ndarray:
    return np.array([p[0], -p[1], -p[2], -p[3]])


def rotated_vectors(T, j, n_vec, q, p_at, V, dV):  # pragma: no cover - compiled inside kernels
    """Body vectors in the global frame and their derivatives, for compiled kernels.

    ``T (J, 12 n, 4)`` stacks the constant Hessians of ``A(p) u_k`` (:func:`rotate_hessian_tensor`
    of each body vector ``u_k``, rows ``12 k + 4 c + l``); for entry ``j`` and the Euler parameters
    ``p = q[p_at]`` (``p_at (4,)`` global indices) this writes ``V[k, c] = (A(p) u_k)_c = p.T p / 2``
    and ``dV[k, c, :] = d(A(p) u_k)_c/dp = T p`` for ``k < n_vec``. Plain Python loops: Numba
    compiles it into the kernels that call it (:func:`petalsim.mbs.revolute_batch.revolute_kernel`,
    :func:`petalsim.mbs.constraints._attachment_kernel`)."""
    for k in range(n_vec):
        for c in range(3):
            s = 0.0
            for l in range(4):
                d = 0.0
                for m in range(4):
                    d += T[j, 12 * k + 4 * c + l, m] * q[p_at[m]]
                dV[k, c, l] = d
                s += d * q[p_at[l]]
            V[k, c] = 0.5 * s


def compiled_rotated_vectors():
    """:func:`rotated_vectors` compiled by Numba (imported on first use)."""
    global _COMPILED
    if _COMPILED is None:
        from numba import njit
        _COMPILED = njit(cache=True, fastmath=False, nogil=True, error_model="numpy")(rotated_vectors)
    return _COMPILED


_COMPILED = None


def rigid_fits(items):
    """Best rigid motions ``x ~ R X + t`` (weighted least squares, Kabsch) of several point sets
    ``[(X (n_i, 3), x (n_i, 3), w (n_i,)), ...]``: ``R (k, 3, 3)``, ``t (k, 3)``, the SVDs in one
    batched call."""
    H, cX, cx = [], [], []
    for X, x, w in items:
        wn = w / w.sum()
        cX.append(wn @ X)
        cx.append(wn @ x)
        H.append((X - cX[-1]).T @ ((x - cx[-1]) * wn[:, None]))
    U, _, Vt = np.linalg.svd(np.array(H))
    V, Ut = np.swapaxes(Vt, 1, 2), np.swapaxes(U, 1, 2)
    D = np.zeros((len(items), 3, 3))
    D[:, 0, 0] = D[:, 1, 1] = 1.0
    D[:, 2, 2] = np.sign(np.linalg.det(V @ Ut))
    R = V @ D @ Ut
    return R, np.array(cx) - np.einsum("kij,kj->ki", R, np.array(cX))
