"""Time integration of constrained mechanical systems.

Workflow::

    import petalsim as ps
    from petalsim.solvers import integrate, NewtonOptions
    system = ps.System(gravity=(0.0, 0.0, -9.81))
    ball = system.add_rigid_body(1.0, [1e-3, 1e-3, 1e-3], position=(0.0, 0.0, 0.0))
    model = system.compile()                     # implements Problem
    rec = integrate(model, t_end=0.5, dt=1e-3, output_every=10, q0=model.q0, v0=model.v0,
                    newton=NewtonOptions(tol=1e-10))
    rec.status, rec.time, rec.q                  # free fall: z(0.5 s) = -1.226 m

``problem`` is a :class:`~petalsim.solvers.problem.Problem` (residuals, iteration matrix,
constraint rates, optional hooks; :meth:`petalsim.mbs.System.compile` builds one). The integrator
knows nothing about bodies: it owns the step formula (index-3 generalized-alpha with
Bottasso-scaled constraints), the modified Newton iteration with LU reuse, and step cuts.
"""
from __future__ import annotations

import importlib

#: public name -> the submodule that defines it (loaded on first use, PEP 562, so that importing
#: one submodule, e.g. ``options`` for the linear solvers' names, does not compile the integrator)
_PUBLIC = {
    "Integrator": "generalized_alpha", "integrate": "generalized_alpha",
    "NewtonOptions": "options", "StepControl": "options", "check_run_arguments": "options",
    "GeneralizedAlpha": "scheme", "Problem": "problem",
    "IntegrationRecord": "record", "State": "record", "StepInfo": "record",
    "Factorization": "superlu", "SingularMatrixError": "factor_check",
    "Status": "status",
}

__all__ = list(_PUBLIC)


def __getattr__(name):
    if name not in _PUBLIC:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))
