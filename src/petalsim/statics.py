"""Path following for nonlinear statics: load control, Crisfield's arc length, displacement control.

The problem is ``r(z, lambda) = f_int(z) - lambda F = 0`` in reduced coordinates ``z``. Each step
is a full Newton iteration on the sparse tangent (one LU per iteration). Convergence is judged on
the scaled increment ``max |scale * dz| < tol`` (positions per mesh size, slopes as they are):
the residual of thin shells stalls at ~1e-6 relative because membrane stiffness dwarfs bending
stiffness, so a plain relative-residual test is not used.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from .solvers.linalg import Factorization

log = logging.getLogger(__name__)


@dataclass
class StaticResult:
    """Converged states along the load path.

    Attributes
    ----------
    load_factors : (n_steps,) load factor of each converged step
    q : (n_steps, n_dof) full coordinates [m, -]
    iterations : (n_steps,) Newton iterations per step
    status : "converged" or "failed"; message says why it stopped
    """

    load_factors: np.ndarray
    q: np.ndarray
    iterations: np.ndarray
    status: str = "converged"
    message: str = ""
    q_ref: np.ndarray = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        return self.status == "converged"

    def displacement(self, nodes) -> np.ndarray:
        """Displacements ``(n_steps, n_nodes_sel, 3)`` [m] of ``nodes`` at every converged step."""
        idx = np.asarray(nodes, dtype=np.int64)
        r = self.q.reshape(self.q.shape[0], self.q_ref.size // 9, 3, 3)[:, idx, 0, :]
        r0 = self.q_ref.reshape(-1, 3, 3)[idx, 0, :]
        return r - r0


def _lu(K):
    return Factorization(K)


def solve_path(residual_tangent, F, n, *, steps, method, max_load, control, tol, max_iter, scale,
               arc_length, expand) -> StaticResult:
    z = np.zeros(n)
    lam = 0.0
    out_lam, out_q, out_it = [], [], []
    status, message = "converged", ""
    dz_prev, dlam_prev = None, None
    ds = arc_length
    for step in range(1, steps + 1):
        try:
            if method == "load":
                z_new, lam_new, it = _newton_load(residual_tangent, z, max_load * step / steps,
                                                  tol, max_iter, scale)
            elif method == "displacement":
                c, target = control
                z_new, lam_new, it = _newton_displacement(residual_tangent, z, lam, F, c,
                                                          target * step / steps, tol, max_iter, scale)
            else:
                z_new, lam_new, it, ds = _arc_length_step(residual_tangent, z, lam, F, ds, dz_prev,
                                                          dlam_prev, tol, max_iter, scale, max_load, steps)
        except (RuntimeError, np.linalg.LinAlgError, FloatingPointError) as exc:
            status, message = "failed", f"step {step}: {exc}"
            log.warning(message)
            break
        dz_prev, dlam_prev = z_new - z, lam_new - lam
        z, lam = z_new, lam_new
        out_lam.append(lam)
        out_q.append(expand(z))
        out_it.append(it)
    q_ref = expand(np.zeros(n))
    q = np.array(out_q) if out_q else np.zeros((0, q_ref.size))
    if not message:
        message = f"{len(out_lam)} steps converged"
    return StaticResult(np.array(out_lam), q, np.array(out_it, dtype=int), status, message, q_ref)


def _converged(dz, scale, tol) -> bool:
    return bool(np.max(np.abs(dz * scale)) < tol)


def _newton_load(rt, z, lam, tol, max_iter, scale):
    z = z.copy()
    for it in range(1, max_iter + 1):
        r, K = rt(z, lam)
        dz = _lu(K).solve(-r)
        if not np.all(np.isfinite(dz)):
            raise RuntimeError(f"Newton produced a non-finite increment at load factor {lam:.6g}")
        z += dz
        if _converged(dz, scale, tol):
            return z, lam, it
    raise RuntimeError(f"Newton did not converge in {max_iter} iterations at load factor {lam:.6g} "
                       f"(last scaled increment {np.max(np.abs(dz * scale)):.3g}); use more steps "
                       "or method='arc-length'")


def _newton_displacement(rt, z, lam, F, c, target, tol, max_iter, scale):
    """Drive ``c . z`` to ``target``; the load factor is the extra unknown (bordered solve)."""
    z = z.copy()
    for it in range(1, max_iter + 1):
        r, K = rt(z, lam)
        lu = _lu(K)
        a = lu.solve(F)
        b = lu.solve(-r)
        ca = c @ a
        if abs(ca) < 1e-300:
            raise RuntimeError("displacement control: the controlled component does not respond to the load")
        dlam = (target - c @ z - c @ b) / ca
        dz = b + dlam * a
        z += dz
        lam += dlam
        if _converged(dz, scale, tol) and abs(dlam) <= tol * max(1.0, abs(lam)):
            return z, lam, it
    raise RuntimeError(f"displacement control did not converge in {max_iter} iterations at target {target:.6g}")


def _arc_length_step(rt, z0, lam0, F, ds, dz_prev, dlam_prev, tol, max_iter, scale, max_load, steps):
    """Crisfield's cylindrical arc length (displacement part only) with adaptive length."""
    r, K = rt(z0, lam0)
    lu = _lu(K)
    a = lu.solve(F)
    if ds is None:   # first step: the length that a load-control increment would give
        ds = (max_load / steps) * np.linalg.norm(a)
    sign = 1.0
    if dz_prev is not None:
        sign = 1.0 if dz_prev @ a + dlam_prev * 0.0 >= 0 else -1.0
    for _ in range(6):
        dlam = sign * ds / np.linalg.norm(a)
        Dz = dlam * a
        Dlam = dlam
        z = z0 + Dz
        for it in range(1, max_iter + 1):
            r, K = rt(z, lam0 + Dlam)
            lu = _lu(K)
            a_k = lu.solve(F)
            b_k = lu.solve(-r)
            # |Dz + b + dl a|^2 = ds^2
            A2 = a_k @ a_k
            A1 = 2 * a_k @ (Dz + b_k)
            A0 = (Dz + b_k) @ (Dz + b_k) - ds ** 2
            disc = A1 * A1 - 4 * A2 * A0
            if disc < 0:
                break
            roots = ((-A1 + np.sqrt(disc)) / (2 * A2), (-A1 - np.sqrt(disc)) / (2 * A2))
            # choose the root keeping the direction of the previous increment
            dl = max(roots, key=lambda x: (Dz + b_k + x * a_k) @ Dz)
            dz = b_k + dl * a_k
            Dz += dz
            Dlam += dl
            z = z0 + Dz
            if _converged(dz, scale, tol):
                ds_next = ds * min(2.0, max(0.5, np.sqrt(6.0 / it)))
                return z, lam0 + Dlam, it, ds_next
        ds *= 0.5
    raise RuntimeError(f"arc length did not converge after halving the arc length 6 times (load factor {lam0:.6g})")
