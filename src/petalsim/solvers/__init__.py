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

from .factor_check import SingularMatrixError
from .generalized_alpha import Integrator, integrate
from .options import NewtonOptions, StepControl, check_run_arguments
from .problem import Problem
from .record import IntegrationRecord, State, StepInfo
from .scheme import GeneralizedAlpha
from .status import Status
from .superlu import Factorization

__all__ = ["GeneralizedAlpha", "IntegrationRecord", "Integrator", "NewtonOptions", "Problem", "StepInfo",
           "State", "StepControl", "integrate", "check_run_arguments", "Factorization", "SingularMatrixError", "Status"]
