"""Redundant constraint equations: a dense rank-revealing QR of the active constraint Jacobian
at the initial configuration, naming the constraints whose equations are dependent."""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..errors import InputError


def check_redundancy(constraints, layout, switches, q0, n, max_entries: int = 4_000_000) -> bool:
    """Raise :class:`InputError` if the active equations of ``constraints`` (rows ``layout``,
    switched by ``switches``) at ``q0`` are linearly dependent; True if checked (or no equations),
    False when skipped (``m * n > max_entries``: then a singular factorization reports it)."""
    act = ~switches.inactive_rows()
    m = int(act.sum())
    if m == 0 or m * n > max_entries:
        return m == 0
    Jd = np.zeros((layout.m, n))
    for c, r, on in zip(constraints, layout.of, switches.active):
        if on:
            _, jd, _ = c.evaluate(q0[c.gdofs], 0.0)
            np.add.at(Jd, (r.grows, r.gcols), jd)
    Jd = Jd[act]
    Jd = Jd / np.maximum(np.abs(Jd).max(axis=1, keepdims=True), 1e-300)
    _, R, piv = sla.qr(Jd.T, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    rank = int(np.sum(d > max(m, n) * np.finfo(float).eps * 1e3 * d[0]))
    if m > n or rank < m:
        owners = []
        for row in np.flatnonzero(act)[piv[rank:]]:
            name = constraints[layout.owner(row)].name
            if name not in owners:
                owners.append(name)
        raise InputError(f"constraints: {m - rank} of the {m} constraint equations are redundant "
                         f"(linearly dependent), involving {owners}; remove the repeated ones "
                         "(e.g. do not fix a body that a joint already fixes, or close a loop "
                         "of revolute joints with a spherical joint)")
    return True
