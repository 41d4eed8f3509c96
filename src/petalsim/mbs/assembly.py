"""The compiled equations of a :class:`~petalsim.mbs.System`, the problem the integrator solves
(:class:`petalsim.solvers.problem.Problem`).

Coordinates: the bodies' coordinates in the order the bodies were added (rigid: ``r, p``; shell:
its element-set vector; hybrid: the modal coordinates). Equations: ``M(q) q'' + Phi_q^T lambda
- Q(q, q', t) = 0`` with ``Q`` = gravity + force elements - quadratic-velocity terms - shell
internal and damping forces, and ``Phi(q, t) = 0`` in the rows of
:class:`~petalsim.mbs.layout.RowLayout`.

:class:`Assembly` is a facade over one module per concept: :mod:`~petalsim.mbs.scales`,
:mod:`~petalsim.mbs.layout` (the rows it owns), :mod:`~petalsim.mbs.constraint_batch`,
:mod:`~petalsim.mbs.residual`, :mod:`~petalsim.mbs.iteration_matrix`,
:mod:`~petalsim.mbs.switching`, :mod:`~petalsim.mbs.corotation`,
:mod:`~petalsim.mbs.diagnostics` and :mod:`~petalsim.mbs.redundancy`. It writes nothing into the
system's bodies, constraints or force elements: which constraints act is its own state
(:meth:`set_active`).
"""
from __future__ import annotations

import numpy as np

from ..solvers.problem import Problem
from .bodies import RigidGroup
from .constraint_batch import ConstraintBatch
from .constraints import AngleConstraint, Normalization
from .corotation import ShellCorotation
from .diagnostics import Diagnostics
from .iteration_matrix import IterationMatrix
from .joints import Revolute
from .layout import RowLayout, SystemLayout, switched_constraints, system_layout
from .redundancy import check_redundancy
from .residual import Residual, stacked_shells
from .scales import model_scales
from .shell_group import ShellBlock
from .switching import ConstraintSwitches, breakpoints


class Assembly(Problem):
    """Compiled model (see module docstring)."""

    def __init__(self, system):
        self.system = system
        self.g = system.gravity
        self.n = system._n
        self._collect_parts(system)
        self._own_rows_and_switches(system)
        self.q0, self.v0 = system._initial_state()
        self._set_scales(system)
        self._build_evaluators()

    def _collect_parts(self, system):
        """The bodies by kind (rigid bodies stacked in one group) and the force elements."""
        rigid = [b for b in system._bodies if b.kind == "rigid"]
        self.group = RigidGroup(rigid) if rigid else None
        self.shells = [ShellBlock(b, self.g) for b in system._bodies if b.kind == "shell"]
        self.hybrid = [b for b in system._bodies if b.kind == "hybrid"]
        self.forces = list(system._forces)

    def _own_rows_and_switches(self, system):
        """The constraints in row order (:mod:`petalsim.mbs.layout`), their rows and switches;
        every constraint and force element reset for a run."""
        cons = ([Normalization(self.group)] if self.group is not None else []) + list(system._constraints)
        self.constraints = cons + switched_constraints(self.forces)
        #: the multiplier rows of :attr:`constraints` (:class:`~petalsim.mbs.layout.RowLayout`)
        self.rows = RowLayout(self.constraints)
        self.m = self.rows.m
        self.joints = [c for c in system._constraints if isinstance(c, Revolute)]
        self.angle_cons = [c for c in self.constraints if isinstance(c, AngleConstraint)]
        self.switches = ConstraintSwitches(self.constraints, self.rows, self.forces)
        self.latches, self.releases = self.switches.latches, self.switches.releases
        for obj in self.constraints + self.forces:
            obj.prepare()

    def _set_scales(self, system):
        """The integrator's weights (:class:`~petalsim.mbs.scales.ModelScales`) and noise floor."""
        sc = self.scales = model_scales(self.n, system._points, self.group, self.shells, self.constraints, self.q0)
        self.L, self.is_length, self.length_rows = sc.L, sc.is_length, sc.length_rows
        self.coordinate_scale, self.newton_scale = sc.coordinate_scale, sc.newton_scale
        self.constraint_scale, self.mass_scale = sc.constraint_scale, sc.mass_scale
        for sh in self.shells:
            sh.set_length(self.L)
        #: round-off level of the force residual [N] (the integrator's multiplier noise floor)
        self.force_noise = max([sh.force_noise for sh in self.shells], default=0.0)

    def _build_evaluators(self):
        """The iteration matrix, the constraint batch, the shells' stack, the residual, the
        co-rotation hooks and the diagnostics, in this order (each may use the ones before)."""
        self._matrix = IterationMatrix(self.n, self.g, self.group, self.shells, self.forces, self.hybrid,
                                       self.constraints, self.rows, self.switches)
        self.batch = ConstraintBatch(self.constraints, self.rows, self.switches, self.q0)
        self.shell_group = stacked_shells(self.shells, self.n, self.q0, self.coordinate_scale)
        self._residual = Residual(self.n, self.g, self.group, self.shells, self.shell_group, self.hybrid,
                                  self.forces, self.batch)
        self._corotation = ShellCorotation(self.shells, self.group)
        self._diagnostics = Diagnostics(self.n, self.g, self.group, self.shells, self.shell_group, self.hybrid,
                                        self.forces, self.joints, self.angle_cons, self.batch, self.switches,
                                        self.scales)
        batched = set() if self.batch.revolutes is None else {id(j) for j in self.batch.revolutes.joints}
        self._unbatched_joints = [j for j in self.joints if id(j) not in batched]

    @property
    def pattern(self):
        """The iteration matrix's :class:`~petalsim.mbs.pattern.SparsePattern`."""
        return self._matrix.pattern

    def layout(self) -> SystemLayout:
        """Where each body's coordinates and each joint's and constraint's multiplier rows sit,
        by handle index (the rows this assembly owns)."""
        return system_layout(self.system, lambda c: self.rows.rows_of(c).row0)

    # ------------------------------------------------------------------ equations
    def residual(self, t, q, v, a, lam):
        return self._residual(t, q, v, a, lam)

    def iteration_matrix(self, t, q, v, a, lam, c_m, c_c, c_k, s):
        return self._matrix(t, q, v, a, lam, c_m, c_c, c_k, s)

    def constraint_residual(self, t, q):
        """``Phi(q, t) (m,)`` only (zero on switched-off rows)."""
        return self.batch.first_order(t, q)[0].copy()

    def constraint_phi_t(self, t):
        return self.batch.phi_t(t)

    def constraint_rates(self, t, q, v):
        return self.batch.rates(t, q, v)

    def constraint_gamma(self, t, q, v):
        return self.batch.gamma(t, q, v)

    # ------------------------------------------------------------------ switching
    def inactive_rows(self):
        return self.switches.inactive_rows()

    def is_active(self, constraint) -> bool:
        return self.switches.is_active(constraint)

    def set_active(self, constraint, active: bool):
        """Switch one of :attr:`constraints` on or off in this compiled model only (e.g. to
        linearize with a latch locked); a run's own switching starts from the constraints'
        initial states."""
        self.switches.set(constraint, active)

    def breakpoints(self) -> np.ndarray:
        """Sorted times [s] where a drive or a spring's release is not smooth."""
        return breakpoints(self.angle_cons, self.forces)

    def event_fraction(self, q):
        """Smallest fraction of the last step at which a latch target was crossed, or None."""
        return self.switches.event_fraction(q)

    def after_step(self, t, q, v, a, lam) -> bool:
        """At an accepted state: the joints' angle references follow it; True if a constraint
        switched (:meth:`ConstraintSwitches.after_step`)."""
        if self.batch.revolutes is not None:
            self.batch.revolutes.accept(q)
        for j in self._unbatched_joints:
            j.accept(q[j.gdofs])
        restart = self.switches.after_step(t, q)
        self.batch.forget()
        return restart

    # ------------------------------------------------------------------ co-rotated factors
    def corotation_reference(self, q):
        return self._corotation.reference(q)

    def translation_rows(self) -> np.ndarray:
        return self._corotation.translation_rows()

    def corotations(self, q, ref):
        return self._corotation.corotations(q, ref)

    # ------------------------------------------------------------------ diagnostics
    def energies(self, q, v, t=None):
        """Kinetic and potential energy ``(T, V)`` [J] (strain, gravity, springs)."""
        return self._diagnostics.mechanics(q, v, t)[:2]

    def momenta(self, q, v):
        """Linear and angular momentum about the origin ``(P, L)``."""
        return self._diagnostics.mechanics(q, v, t=None, energy=False)[2:4]

    def linear_momentum(self, q, v):
        return self._diagnostics.linear_momentum(q, v)

    def center_of_mass(self, q):
        return self._diagnostics.mechanics(q, np.zeros(self.n), t=None, energy=False)[4]

    @property
    def has_shell_group(self) -> bool:
        """True when the ANCF shells are evaluated stacked (:meth:`shell_strain_energies` then
        computes their strain energies for several states at once)."""
        return self.shell_group is not None

    def shell_strain_energies(self, Q) -> np.ndarray | None:
        """The ANCF shells' total strain energy [J] of each state ``Q (n_states, n)``, computed
        together, for :meth:`output`'s ``shell_strain_energy``; ``None`` without a stacked shell
        group (then each output computes its own)."""
        if self.shell_group is None:
            return None
        return self.shell_group.strain_energies_of_states(Q).sum(axis=1)

    def output(self, t, q, v, a, lam, shell_strain_energy=None):
        return self._diagnostics.output(t, q, v, a, lam, shell_strain_energy)

    def constraint_violation(self, phi) -> float:
        return self._diagnostics.constraint_violation(phi)

    def check_redundancy(self, max_entries: int = 4_000_000):
        """Raise :class:`~petalsim.errors.InputError` if the active constraint equations are
        linearly dependent (:func:`petalsim.mbs.redundancy.check_redundancy`)."""
        return check_redundancy(self.constraints, self.rows, self.switches, self.q0, self.n, max_entries)
