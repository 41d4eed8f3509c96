"""Build the F-DST multibody model from a :class:`~petalsim.fdst.scenario.Scenario`.

The telescope is only a description made of the general parts: nine ANCF shell bodies (center
octagon C and petals A1..A8) on the deployed paraboloid, a revolute joint per petal between two
rigid brackets bonded along its hinge edge, a drive per petal (elastic hinge, servo or hold), and
the mount: the center mirror is bonded to a rigid hub (every node on the hub circle follows the
hub's rigid motion, position and slopes), which is clamped (``support = "center-fixed"``) or is
part of the rigid spacecraft (hub + shaft + satellite cube, one rigid body) floating free. No
shell hangs on a single node.

Each petal's element is built on its *deployed* mesh (the stress-free reference) and the body
starts from that mesh rotated rigidly about its hinge axis by the fold angle, so the folded
start is stress free.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..elements.kirchhoff import KirchhoffShell
from ..errors import InputError
from ..laminate import Laminate
from ..mbs import System
from .scenario import Scenario, servo_breakpoints, servo_motion
from .geometry import MirrorGeometry
from .names import PETALS


@dataclass
class FdstModel:
    """The assembled system and the handles the metrics need."""

    scenario: Scenario
    geometry: MirrorGeometry
    system: System
    center: object                      # BodyHandle of the center mirror
    petals: list                        # BodyHandles A1..A8
    joints: list                        # JointHandles A1..A8
    spacecraft: object | None           # BodyHandle of hub + shaft + satellite (free-floating)
    satellite_offset: np.ndarray        # satellite centre relative to the spacecraft CoM [m]
    fold_angles: np.ndarray             # (8,) [rad]
    forward: np.ndarray                 # (8,) bool
    brackets: list = field(default_factory=list)   # BodyHandles of the petal-side hinge brackets
    elements: dict = field(default_factory=dict)
    center_brackets: list = field(default_factory=list)   # BodyHandles of the center-side hinge brackets


def build_geometry(sc: Scenario) -> MirrorGeometry:
    g, m = sc.geometry, sc.mesh
    return MirrorGeometry(focal_length=g.focal_length, aperture_radius=g.aperture_radius,
                          center_circum_radius=0.5 * g.center_circumdiameter, hub_radius=g.hub_radius,
                          n_center=m.center_n, n_center_radial=m.center_n_radial,
                          center_grading=m.center_grading, n_radial=m.petal_n_radial, n_circ=m.petal_n_circ,
                          petal_grading=m.petal_grading, hinge_fractions=tuple(g.hinge_fractions),
                          hinge_grading=m.hinge_grading,
                          flat_petals=tuple(sc.petals[n].method == "ancf-plate" for n in PETALS))


def build_laminate(sc: Scenario, extra_angle: float = 0.0) -> Laminate:
    """The mirror laminate, ply angles [rad] measured from each sub-mirror's reference direction
    (``extra_angle`` [rad] is added to every ply angle)."""
    spec = sc.laminate
    ply = spec.ply_material()
    return Laminate([(ply, spec.ply_thickness, a + extra_angle) for a in spec.angles])


def spacecraft_inertia(sc: Scenario, geo: MirrorGeometry | None = None):
    """Mass [kg], CoM z [m], inertia about the CoM (3, 3) [kg m^2] and satellite centre z [m] of
    the rigid spacecraft: the satellite cube, a slender shaft from the vertex along -z, the hub
    flange (a uniform disk at the vertex) and the mirror laminate inside the hub circle, which
    moves with the hub."""
    g, m = sc.geometry, sc.mass
    geo = geo or build_geometry(sc)
    L, a = g.shaft_length, g.satellite_edge
    z_shaft, z_sat = -0.5 * L, -L - 0.5 * a
    m_disk, z_disk, I_disk = geo.hub_disk(build_laminate(sc).areal_density)
    rh = g.hub_radius
    parts = [  # (mass, CoM height, inertia about its own CoM)
        (m.satellite, z_sat, np.eye(3) * (m.satellite * a * a / 6.0)),
        (m.shaft, z_shaft, np.diag([1.0, 1.0, 0.0]) * (m.shaft * L * L / 12.0)),  # slender rod
        (m.hub, 0.0, np.diag([0.25, 0.25, 0.5]) * (m.hub * rh * rh)),
        (m_disk, z_disk, I_disk),
    ]
    M = sum(p[0] for p in parts)
    zc = sum(p[0] * p[1] for p in parts) / M
    J = sum(I + mi * (zi - zc) ** 2 * np.diag([1.0, 1.0, 0.0]) for mi, zi, I in parts)
    return M, zc, J, z_sat


def shell_options(sc: Scenario) -> dict:
    """The scenario's element options (``KirchhoffShell`` keywords: quadrature, membrane strains)."""
    return dict(quadrature=sc.mesh.quadrature, membrane=sc.mesh.membrane,
                stabilization=sc.mesh.membrane_stabilization)


def build_model(sc: Scenario) -> FdstModel:
    geo = build_geometry(sc)
    system = System(gravity=None)
    beta = sc.laminate.structural_damping
    shell = shell_options(sc)
    center_lam = build_laminate(sc)
    cmesh = geo.center_mesh
    ref_angle = sc.laminate.center_reference_angle
    if ref_angle:
        cmesh = cmesh.with_directions(np.array([np.cos(ref_angle), np.sin(ref_angle), 0.0]))
    c_el = KirchhoffShell(cmesh, center_lam, **shell)
    spacecraft, sat_offset = None, np.zeros(3)
    hybrid_center = sc.center.method == "hcm"

    def add_spacecraft():
        M, zc, J, z_sat = spacecraft_inertia(sc, geo)
        return (system.add_rigid_body(M, J, (0.0, 0.0, zc), name="spacecraft"),
                np.array([0.0, 0.0, z_sat - zc]))
    if hybrid_center and sc.support == "free-floating":     # the modal center's frame: first
        spacecraft, sat_offset = add_spacecraft()
    if hybrid_center:
        center = _hybrid_center(system, sc, geo, c_el, spacecraft, beta)
    else:
        center = system.add_shell(c_el, damping=beta, name="C")
    elements = {"C": c_el}
    petal_lam = build_laminate(sc)
    petals, joints, brackets, center_brackets = [], [], [], []
    fold = np.zeros(8)
    fwd = np.zeros(8, dtype=bool)
    for k, name in enumerate(PETALS):
        spec = getattr(sc.petals, name)
        fwd[k] = spec.fold == "forward"
        fold[k] = spec.fold_angle
        el = KirchhoffShell(geo.petal_mesh(k), petal_lam, **shell)
        elements[name] = el
        R, t = geo.fold_transform(k, bool(fwd[k]), fold[k])
        if spec.method == "hcm":
            body = None                    # the modal body is built on its bracket in _hinge
        else:
            c = el.q_ref.reshape(-1, 3) @ R.T
            c[0::3] += t
            body = system.add_shell(el, q0=c.ravel(), damping=beta, name=name)
        joint, center_bracket, bracket, body = _hinge(system, sc, geo, k, center, body, bool(fwd[k]), fold[k], R,
                                                      t, name, element=el, damping=beta)
        petals.append(body)
        joints.append(joint)
        brackets.append(bracket)
        center_brackets.append(center_bracket)
        _add_drive(system, sc, joint, spec, fold[k])
    if not hybrid_center:                       # (a modal center is clamped on its frame, the hub)
        if sc.support == "center-fixed":
            system.fix(center, nodes=geo.hub_nodes, dofs="all", name="hub_clamp")
        else:
            spacecraft, sat_offset = add_spacecraft()
            system.attach(center, spacecraft, geo.hub_nodes, name="hub_bond")
    return FdstModel(sc, geo, system, center, petals, joints, spacecraft, sat_offset, fold, fwd,
                     brackets, elements, center_brackets)


def _hybrid_center(system: System, sc: Scenario, geo: MirrorGeometry, element, spacecraft, damping):
    """The center mirror by the hybrid coordinate method: a modal body on the hub (a rigid hub
    held fixed when center-fixed, else the spacecraft it is part of), clamped on the hub circle,
    with the eight hinge brackets' edge segments as Craig-Bampton interfaces (markers)."""
    if spacecraft is None:
        frame = system.add_rigid_body(1e-3, np.eye(3) * 1e-7, (0.0, 0.0, 0.0), name="hub")
        system.fix(frame, name="hub_clamp")
    else:
        frame = spacecraft
    markers = [geo.hinge_edge_nodes(k)[0] for k in range(8)]
    try:
        return system.add_hybrid_shell(frame, element, geo.hub_nodes, sc.hcm.n_modes, damping=damping,
                                      name="C", markers=markers)
    except InputError as exc:
        raise InputError(f"hcm.{exc} on the center mirror's mesh; use fewer modes or a finer mesh") from None


def _hinge(system: System, sc: Scenario, geo: MirrorGeometry, k: int, center, petal, forward: bool,
           theta0: float, R: np.ndarray, t: np.ndarray, name: str, element=None, damping=0.0):
    """A revolute hinge between two rigid brackets, one bonded (position and slopes) to the
    center mirror's edge nodes between the hinge points, one to the petal's.

    Why brackets: a drive torque measured from the shells' own normals at two hinge nodes acts
    as point couples on a 2 mm laminate and bends it locally (mesh-dependent, and Newton fails
    for the elastic hinge's 2.5 N m start torque); a bracket spreads it along the edge as a real
    hinge fitting does. The joint turns the petal open: its angle is the opening angle (0 folded,
    the fold angle deployed), positive about the reversed fold axis, so that the library's joint
    angle, rate and torque are the opening angle, its rate and the drive's opening torque. A
    hybrid-coordinate petal (``petal`` None) is a modal body on the petal-side bracket, clamped
    on the same nodes. Returns the joint handle, the center-side bracket, the petal-side bracket
    (the rigid frame of the petal's root) and the petal's body handle."""
    nodes_c, nodes_p = geo.hinge_edge_nodes(k)
    P = geo.hinge_points(k)
    mid = P.mean(axis=0)
    length = float(np.linalg.norm(P[1] - P[0]))
    m = sc.mass.hinge_bracket
    # a slender bar along the edge (body x axis along the edge tangent)
    ex = geo.edge_tangent(k)
    ez = np.array([0.0, 0.0, 1.0])
    A = np.column_stack([ex, np.cross(ez, ex), ez])
    J = np.eye(3) * (m * length ** 2 / 12.0)   # about every axis: a near-zero moment about the bar axis makes the iteration matrix ill-conditioned
    bc = system.add_rigid_body(m, J, mid, orientation=A, name=f"bracket_C{k + 1}")
    bp = system.add_rigid_body(m, J, R @ mid + t, orientation=R @ A, name=f"bracket_{name}")
    system.attach(center, bc, nodes_c, name=f"bond_C{k + 1}")
    if petal is None:
        try:
            petal = system.add_hybrid_shell(bp, element, nodes_p, sc.hcm.n_modes, frame_reference=(mid, A),
                                           damping=damping, name=name)
        except InputError as exc:
            raise InputError(f"hcm.{exc} on petal {name}'s mesh; use fewer modes or a finer mesh") from None
    else:
        system.attach(petal, bp, nodes_p, name=f"bond_{name}")
    joint = system.add_revolute(bc, bp, point=P[0], axis=-geo.fold_axis(k, forward), initial_angle=0.0,
                                name=f"hinge_{name}")
    return joint, bc, bp, petal


def _add_drive(system: System, sc: Scenario, joint, spec, theta0: float) -> None:
    """The petal's drive on its hinge joint (whose angle is the opening angle, see :func:`_hinge`)."""
    t0 = spec.start_time
    if spec.drive == "servo":
        law = sc.servo

        def angle(t, law=law, t0=t0, th=theta0):
            return th - float(servo_motion(law, th, max(0.0, t - t0))[0])

        def rate(t, law=law, t0=t0, th=theta0):
            return -float(servo_motion(law, th, max(0.0, t - t0))[1]) if t > t0 else 0.0

        def accel(t, law=law, t0=t0, th=theta0):
            return -float(servo_motion(law, th, max(0.0, t - t0))[2]) if t > t0 else 0.0

        system.add_servo(joint, angle, rate, accel,
                         breakpoints=[t0 + b for b in servo_breakpoints(law, theta0)])
    elif spec.drive == "elastic":
        e = sc.elastic
        # the spring is free at the fold angle plus the offset (a preload beyond the stop) and the
        # latch stops the petal at the fold angle (deployed)
        system.add_torsional_spring_damper(joint, e.stiffness, e.damping, target_angle=theta0 + e.free_angle_offset,
                                           latch=e.latch, latch_angle=theta0, release_time=e.release_time,
                                           start_time=t0)
    else:   # hold: the petal stays folded, held by its hinge
        system.add_servo(joint, lambda t: 0.0, lambda t: 0.0, lambda t: 0.0)
