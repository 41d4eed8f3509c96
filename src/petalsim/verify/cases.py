"""Verification cases of the ANCF thin-shell element against references no one here wrote (one function per published case).

Each case is a function returning a list of :class:`Check` (computed value, reference, relative
error, tolerance). ``petalsim verify`` runs them all and the test suite asserts them, so the
numbers in the report are the numbers that are tested.

Workflow::

    from petalsim.verify import cases
    for check in cases.run_all():
        print(check.line())
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from .. import mesh as meshes
from ..fdst import mesh as fmesh
from ..elements.kirchhoff import KirchhoffShell
from ..laminate import Laminate
from ..materials import T300_5208
from ..shell_model import ShellModel
from . import navier, references as ref


@dataclass(frozen=True)
class Check:
    """One verified number: ``passed`` when ``rel_error <= tolerance``."""

    case: str
    quantity: str
    computed: float
    reference: float
    rel_error: float
    tolerance: float
    source: str

    @property
    def passed(self) -> bool:
        return bool(self.rel_error <= self.tolerance)

    def line(self) -> str:
        flag = "ok  " if self.passed else "FAIL"
        return (f"{flag} {self.case:<28s} {self.quantity:<34s} {self.computed:>13.6g} "
                f"{self.reference:>13.6g} {self.rel_error:>9.2e} <= {self.tolerance:.0e}")

    def as_dict(self) -> dict:
        d = asdict(self)
        d["passed"] = self.passed
        return d


def _check(case, quantity, computed, reference, tol, source, *, absolute=False) -> Check:
    computed, reference = float(computed), float(reference)
    err = abs(computed - reference) if absolute else abs(computed - reference) / abs(reference)
    return Check(case, quantity, computed, reference, err, tol, source)


# ---------------------------------------------------------------------- element contract
def _fdst_petal_mesh():
    return fmesh.paraboloid_petal(1.0, 0.175, 0.5, 4, 4)


def _fdst_laminate():
    return Laminate([(T300_5208, 0.125e-3, np.radians(90.0))] * 16)


def rigid_body_motion() -> list[Check]:
    """A large rigid rotation + translation of a curved F-DST petal gives zero internal force."""
    mesh = _fdst_petal_mesh()
    lam = _fdst_laminate()
    Q = Rotation.from_rotvec([0.9, -1.7, 0.4]).as_matrix()
    out = []
    for curvature in ("exact", "ignored"):
        el = KirchhoffShell(mesh, lam, curvature=curvature)
        c = el.q_ref.reshape(-1, 3) @ Q.T
        c[0::3] += (0.3, -2.0, 5.0)
        f = np.abs(el.internal_force(c.ravel())).max() / np.abs(lam.abd).max()
        if curvature == "exact":
            out.append(_check("rigid_body_motion", "max|f| / max|ABD| (curved ref.)", f, 0.0, 1e-12,
                              "exact: rigid motion is strain free", absolute=True))
        else:
            # the flat-plate element is not stress free in the curved reference: f is O(D kappa)
            out.append(Check("rigid_body_motion", "max|f| / max|ABD| (curv. ignored) > 1e-9", f,
                             1e-9, 0.0 if f > 1e-9 else math.inf, 0.0,
                             "must be non-zero: the paper's flat ANCF plate"))
    return out


def orientation_invariance() -> list[Check]:
    """The cantilever in the x-y plane loaded along z, the same in the x-z plane loaded along y
    and in an arbitrary orientation give the same tip displacement (1e-9 relative)."""
    iso = Laminate.isotropic(E=1.2e6, nu=0.3, density=1.0, thickness=0.1)
    base = meshes.rectangle(10.0, 1.0, nx=8, ny=2)
    rotations = {"x-y plane": np.eye(3),
                 "x-z plane": Rotation.from_euler("x", 90, degrees=True).as_matrix(),
                 "arbitrary": Rotation.from_euler("zyx", [0.3, 1.1, -0.8]).as_matrix()}
    clamp = base.nodes_where(lambda p: np.isclose(p[:, 0], 0.0))
    tip = base.nodes_where(lambda p: np.isclose(p[:, 0], 10.0))
    tips = {}
    for name, R in rotations.items():
        model = ShellModel(base.transformed(R, (1.0, -2.0, 0.5)), iso)
        model.clamp(clamp)
        model.add_force(tip, R @ np.array([0.0, 0.0, 2.0]) / len(tip))
        res = model.solve_static(steps=4)
        tips[name] = res.displacement(tip)[-1].mean(axis=0) @ R
    w0 = tips["x-y plane"]
    return [_check("orientation_invariance", f"tip displacement, {name}",
                   np.linalg.norm(v), np.linalg.norm(w0), 1e-9, "same problem, rotated")
            for name, v in tips.items() if name != "x-y plane"] + [
        _check("orientation_invariance", "difference x-z vs x-y / |u|",
               np.linalg.norm(tips["x-z plane"] - w0) / np.linalg.norm(w0), 0.0, 1e-9,
               "same problem, rotated", absolute=True)]


def tangent_finite_difference() -> list[Check]:
    """Tangent stiffness against central differences of the internal forces (curved mesh,
    unsymmetric laminate, large random deformation)."""
    mesh = _fdst_petal_mesh()
    lam = Laminate([(T300_5208, 0.5e-3, a) for a in np.radians([0, 45, -30, 90])])
    out = []
    for quad in ("assumed", "compatible"):
        el = KirchhoffShell(mesh, lam, membrane=quad)
        rng = np.random.default_rng(7)
        q = el.q_ref + 0.02 * rng.standard_normal(el.n_dof)
        _, K = el.internal_force_and_tangent(q)
        dq = rng.standard_normal(el.n_dof)
        h = 1e-7
        df = (el.internal_force(q + h * dq) - el.internal_force(q - h * dq)) / (2 * h)
        err = np.linalg.norm(K @ dq - df) / np.linalg.norm(df)
        out.append(_check("tangent_fd", f"|K dq - df| / |df| ({quad} membrane)", err, 0.0, 1e-6,
                          "central finite differences", absolute=True))
    return out


# ---------------------------------------------------------------------- patch tests
class _BendingOnly:
    """A laminate stand-in with only the bending block D of ``lam`` (A = B = 0)."""

    def __init__(self, lam):
        self.abd = np.zeros((6, 6))
        self.abd[3:, 3:] = np.asarray(lam.abd)[3:, 3:]
        self.areal_density = 1.0


def _plane(U, V):
    U, V = np.asarray(U, float), np.asarray(V, float)
    one, zero = np.ones_like(U), np.zeros_like(U)
    return np.stack([U, V, zero], -1), np.stack([one, zero, zero], -1), np.stack([zero, one, zero], -1)


def patch_charts(focal_length: float = 1.0) -> dict:
    """2 x 2 charts of the F-DST meshes' element shapes, flat and on the paraboloid: trapezoids
    (a petal), kites (the octagon cut in four) and the center O-grid's trapezoids."""
    shapes = {"trapezoid": fmesh.paraboloid_petal(focal_length, 0.175, 0.5, 2, 2),
              "kite": fmesh.paraboloid_octagon(focal_length, 0.175, 2),
              "ring": fmesh.paraboloid_octagon_ring(focal_length, 0.175, 0.03, 2, 2, 1.5 ** 2)}
    out = {}
    for name, m in shapes.items():
        for surf, tag in ((_plane, "flat"), (meshes.paraboloid_surface(focal_length), "curved")):
            out[f"{name}, {tag}"] = meshes.from_chart(m.chart, m.quads, surf, m.node_sets)
    return out


_FIELDS = {"w = x^2/2": (lambda x, y: (x * x / 2, x, 0 * x, 1.0, 0.0, 0.0)),
           "w = y^2/2": (lambda x, y: (y * y / 2, 0 * x, y, 0.0, 1.0, 0.0)),
           "w = xy": (lambda x, y: (x * y, y, x, 0.0, 0.0, 1.0))}


def _exact_bending_energy(mesh, field, s, lam, focal_length, curved, n=12) -> float:
    """``1/2 int kappa . D kappa dA`` of ``r = R + s w e_z`` on the exact surface (analytic
    derivatives, n x n Gauss points over each element's chart)."""
    from ..elements.shell_reference import tensor_to_voigt
    from .quadrature_helpers import chart_rule
    x, wts = chart_rule(mesh, n)
    X, Y = x[:, 0], x[:, 1]
    c0 = 1.0 / (4.0 * focal_length) if curved else 0.0
    _, wx, wy, wxx, wyy, wxy = field(X, Y)
    one, zero = np.ones_like(X), np.zeros_like(X)

    def surface(a):
        ru = np.stack([one, zero, 2 * c0 * X + a * wx], -1)
        rv = np.stack([zero, one, 2 * c0 * Y + a * wy], -1)
        sec = np.stack([2 * c0 + a * wxx * one, 2 * c0 + a * wyy * one, a * wxy * one], -1)
        nrm = np.cross(ru, rv)
        L = np.linalg.norm(nrm, axis=-1)
        return ru, rv, L, sec * (nrm[:, 2] / L)[:, None], nrm / L[:, None]   # b_ab = r_ab . n

    R1, R2, L0, B0, N0 = surface(0.0)
    _, _, _, b, _ = surface(s)
    e1 = R1 / np.linalg.norm(R1, axis=-1, keepdims=True)
    G, E = np.stack([R1, R2], -1), np.stack([e1, np.cross(N0, e1)], -1)
    c = np.linalg.solve(G.swapaxes(-1, -2) @ G, G.swapaxes(-1, -2) @ E)
    kap = -np.einsum("...ij,...j->...i", tensor_to_voigt(c), b - B0)
    D = np.asarray(lam.abd)[3:, 3:]
    return 0.5 * float(np.sum(wts * L0 * np.einsum("qi,ij,qj->q", kap, D, kap)))


def _patch_state(el, field, s):
    x, y = el.mesh.chart[:, 0], el.mesh.chart[:, 1]
    w, wx, wy, *_ = field(x, y)
    q = el.q_ref.reshape(-1, 3, 3).copy()
    q[:, 0, 2] += s * w
    q[:, 1, 2] += s * wx
    q[:, 2, 2] += s * wy
    return q.ravel()


def patch_test(tol: float = 1e-8) -> list[Check]:
    """Constant-curvature patch test on trapezoid, kite and O-grid charts, flat and curved.

    Exact nodal values of ``w = x^2/2, y^2/2, xy`` (amplitude 1e-3, along z). Flat: the element's
    energy ``1/2 dq.K dq`` against ``1/2 A kappa.D kappa`` (the membrane strain of the linear
    theory is zero). Curved (on the F-DST paraboloid): the element's bending energy (a laminate
    with only its D block, full nonlinear strains) against the exact change of curvature of the
    analytic field on the exact surface. Both equal to round-off only if the interpolation
    reproduces every quadratic field of the chart."""
    lam = Laminate.isotropic(E=1e9, nu=0.3, density=1.0, thickness=0.01)
    D = np.asarray(lam.abd)[3:, 3:]
    s = 1e-3
    out = []
    for name, mesh in patch_charts().items():
        curved = name.endswith("curved")
        for label, field in _FIELDS.items():
            if curved:
                el = KirchhoffShell(mesh, _BendingOnly(lam))
                Uh = el.strain_energy(_patch_state(el, field, s))
                Ue = _exact_bending_energy(mesh, field, s, lam, 1.0, True)
            else:
                el = KirchhoffShell(mesh, lam)
                dq = _patch_state(el, field, s) - el.q_ref
                _, K = el.internal_force_and_tangent(el.q_ref)
                Uh = 0.5 * dq @ (K @ dq)
                k = s * np.array(field(0.0, 0.0)[3:]) * np.array([1.0, 1.0, 2.0])
                Ue = 0.5 * float(mesh.chart_areas().sum()) * k @ D @ k
            out.append(_check("patch_test", f"U_h/U_exact {label}, {name}", Uh / Ue, 1.0, tol,
                              "exact: a quadratic field has constant curvature"))
    return out


def membrane_patch_test(tol: float = 1e-8) -> list[Check]:
    """Constant membrane strain (u = a x + b y, v = c x + d y in the plane) on the flat charts:
    the assumed-strain membrane reproduces it exactly (energy against ``1/2 A eps.A eps``)."""
    lam = Laminate.isotropic(E=1e9, nu=0.3, density=1.0, thickness=0.01)
    A = np.asarray(lam.abd)[:3, :3]
    a, b, c, d = 1e-4, 3e-5, -2e-5, 2e-4
    out = []
    for name, mesh in patch_charts().items():
        if not name.endswith("flat"):
            continue
        el = KirchhoffShell(mesh, lam)
        x, y = mesh.chart[:, 0], mesh.chart[:, 1]
        dq = np.zeros((mesh.n_nodes, 3, 3))
        dq[:, 0, 0], dq[:, 0, 1] = a * x + b * y, c * x + d * y
        dq[:, 1, 0], dq[:, 1, 1], dq[:, 2, 0], dq[:, 2, 1] = a, c, b, d
        _, K = el.internal_force_and_tangent(el.q_ref)
        Uh = 0.5 * dq.ravel() @ (K @ dq.ravel())
        eps = np.array([a, d, b + c])
        Ue = 0.5 * float(mesh.chart_areas().sum()) * eps @ A @ eps
        out.append(_check("membrane_patch_test", f"U_h/U_exact constant strain, {name}", Uh / Ue, 1.0,
                          tol, "exact: a linear field has constant strain"))
    return out


# ---------------------------------------------------------------------- laminates
def t300_reduced_stiffness() -> list[Check]:
    Q = T300_5208.reduced_stiffness() / 1e9
    src = "Tsai & Hahn (1980), T300/5208"
    return [_check("t300_5208", name, Q[i, j], val, 2e-3, src)
            for name, (i, j), val in (("Q11 [GPa]", (0, 0), 181.8), ("Q22 [GPa]", (1, 1), 10.35),
                                      ("Q12 [GPa]", (0, 1), 2.897), ("Q66 [GPa]", (2, 2), 7.17))]


# ---------------------------------------------------------------------- Navier plates
def _ss_plate(lam, a: float, n: int) -> tuple[ShellModel, int]:
    mesh = meshes.rectangle(a, a, n, n)
    model = ShellModel(mesh, lam)
    x, y = mesh.nodes[:, 0], mesh.nodes[:, 1]
    ex = np.flatnonzero(np.isclose(x, 0) | np.isclose(x, a))
    ey = np.flatnonzero(np.isclose(y, 0) | np.isclose(y, a))
    model.pin(np.union1d(ex, ey))
    # simply supported: w = 0 along the edge, so its tangential slope of w vanishes too
    model.fix_components(ex, [2], "r_v")
    model.fix_components(ey, [2], "r_u")
    center = int(np.flatnonzero(np.isclose(x, a / 2) & np.isclose(y, a / 2))[0])
    return model, center


def navier_plates(n: int = 16) -> list[Check]:
    """Simply supported square plates, a/h = 100: uniform-load center deflection and the
    fundamental frequency against the Navier series of classical lamination theory."""
    a, h, q0 = 1.0, 0.01, 1.0
    plates = {"isotropic": Laminate.isotropic(E=70e9, nu=0.3, density=2700.0, thickness=h),
              "cross-ply [0/90/90/0]": Laminate([(T300_5208, h / 4, t) for t in np.radians([0, 90, 90, 0])])}
    src = "Navier series, CLPT (Reddy 2004, ch. 5-6)"
    out = []
    for name, lam in plates.items():
        model, c = _ss_plate(lam, a, n)
        model.add_surface_load((0.0, 0.0, q0))
        w = model.displacement(model.solve_linear(), [c])[0, 2]
        w_ref = navier.navier_deflection(lam, a, a, a / 2, a / 2, q0=q0)
        out.append(_check("navier_" + name.split()[0], f"{name}: w_center [m]", w, w_ref, 1e-2, src))
        f1 = model.modes(1)[0][0]
        f_ref = navier.navier_lowest_frequency(lam, lam.areal_density, a, a)[0] / (2 * math.pi)
        out.append(_check("navier_" + name.split()[0], f"{name}: f1 [Hz]", f1, f_ref, 1e-2, src))
    return out


# ---------------------------------------------------------------------- Sze, Liu & Lo (2004)
def sze_cantilever(nx: int = 16) -> list[Check]:
    """Cantilever strip under end shear force, 16 x 1 mesh: -U and W of the tip at every
    tabulated load level from P/Pmax = 0.1 up (the 0.05 row has 2 significant digits in U)."""
    b = ref.SZE_CANTILEVER_END_SHEAR
    g, m, p = b.geometry, b.material, b.load
    lam = Laminate.isotropic(E=m["E"], nu=m["nu"], density=1.0, thickness=g["h"])
    mesh = meshes.rectangle(g["L"], g["b"], nx, 1)
    model = ShellModel(mesh, lam)
    model.clamp(mesh.nodes_where(lambda x: np.isclose(x[:, 0], 0.0)))
    tip = mesh.nodes_where(lambda x: np.isclose(x[:, 0], g["L"]))
    model.add_force(tip, (0.0, 0.0, p["Pmax"] / len(tip)))
    res = model.solve_static(steps=20)
    u = res.displacement(tip).mean(axis=1)
    tab = b.table
    lf = tab.load_fraction
    rows = lf >= 0.1 - 1e-12
    U = np.interp(lf[rows], res.load_factors, -u[:, 0])
    W = np.interp(lf[rows], res.load_factors, u[:, 2])
    eU = np.abs(U - tab.column("-U_tip")[rows]) / tab.column("-U_tip")[rows]
    eW = np.abs(W - tab.column("W_tip")[rows]) / tab.column("W_tip")[rows]
    src = b.source
    return [_check("sze_cantilever", "W_tip at Pmax", W[-1], tab.column("W_tip")[-1], 2e-2, src),
            _check("sze_cantilever", "-U_tip at Pmax", U[-1], tab.column("-U_tip")[-1], 2e-2, src),
            Check("sze_cantilever", f"max rel. error W over {rows.sum()} rows", float(eW.max()), 0.0,
                  float(eW.max()), 2e-2, src),
            Check("sze_cantilever", f"max rel. error -U over {rows.sum()} rows", float(eU.max()), 0.0,
                  float(eU.max()), 2e-2, src)]


def sze_slit_annular_plate(nr: int = 8, ntheta: int = 48, steps: int = 20) -> list[Check]:
    """Slit annular plate under a lifting line force: W_A (inner) and W_B (outer corner of the
    loaded slit edge) at every tabulated load level from P/Pmax = 0.1 up."""
    b = ref.SZE_SLIT_ANNULAR_PLATE
    g, m = b.geometry, b.material
    lam = Laminate.isotropic(E=m["E"], nu=m["nu"], density=1.0, thickness=g["h"])
    mesh = meshes.annular_sector(g["R_i"], g["R_o"], 2.0 * np.pi, nr, ntheta)
    model = ShellModel(mesh, lam)
    s = mesh.node_sets
    model.clamp(s["end"])
    model.add_edge_load(s["start"], (0.0, 0.0, b.load["q_max"]))
    A, B = s["start"][0], s["start"][-1]
    res = model.solve_static(steps=steps)
    d = res.displacement([A, B])[:, :, 2]
    tab = b.table
    lf = tab.load_fraction
    # compare at the tabulated levels that are load steps (no interpolation error)
    rows = (lf >= 0.1 - 1e-12) & np.isclose(lf[:, None], res.load_factors[None, :], atol=1e-9).any(axis=1)
    out = []
    for j, name in enumerate(("W_A", "W_B")):
        W = np.interp(lf[rows], res.load_factors, d[:, j])
        e = np.abs(W - tab.column(name)[rows]) / tab.column(name)[rows]
        out.append(_check("sze_slit_annular", f"{name} at Pmax", W[-1], tab.column(name)[-1], 2e-2, b.source))
        out.append(Check("sze_slit_annular", f"max rel. error {name} over {rows.sum()} rows",
                         float(e.max()), 0.0, float(e.max()), 2e-2, b.source))
    return out


def pinched_cylinder_model(n: int, load: float = 1.0):
    """Octant of the pinched cylinder on rigid diaphragms: the model, point A and point B."""
    b = ref.SZE_PINCHED_CYLINDER
    g, m = b.geometry, b.material
    lam = Laminate.isotropic(E=m["E"], nu=m["nu"], density=1.0, thickness=g["h"])
    R, L = g["R"], g["L"]
    mesh = meshes.cylindrical_panel(R, L / 2, 0.5 * np.pi, n, n)     # axis x, phi from +z toward +y
    model = ShellModel(mesh, lam)
    s = mesh.node_sets
    # rigid diaphragm at x = 0: the end section keeps its shape in its plane (y, z of r and of
    # the circumferential slope fixed), axial motion and rotation about the edge are free
    model.fix_components(s["x0"], [1, 2], "r")
    model.fix_components(s["x0"], [1, 2], "r_v")
    model.symmetry(s["x1"], (1.0, 0.0, 0.0))
    model.symmetry(s["phi0"], (0.0, 1.0, 0.0))
    model.symmetry(s["phi1"], (0.0, 0.0, 1.0))
    A = int(np.intersect1d(s["x1"], s["phi0"])[0])      # (L/2, 0, R): under the load
    B = int(np.intersect1d(s["x1"], s["phi1"])[0])      # (L/2, R, 0)
    model.add_force([A], (0.0, 0.0, -load))
    return model, A, B


def pinched_cylinder_linear(n: int = 16) -> list[Check]:
    """Linear pinched cylinder (L/R = 2, R/h = 100, nu = 0.3): |W_A| E h / P = 164.24."""
    model, A, _ = pinched_cylinder_model(n, load=0.25)      # P = 1 on the full cylinder
    m = ref.SZE_PINCHED_CYLINDER.material
    w = -model.displacement(model.solve_linear(), [A])[0, 2] * m["E"] * 1.0
    return [_check("pinched_cylinder_linear", "|W_A| E h / P", w, 164.24, 2e-2,
                   "Lindberg, Olson & Cowper (1969); MacNeal & Harder (1985) 1.8248e-5")]


def sze_pinched_cylinder(n: int = 24, w_max: float = 88.0, steps: int = 88) -> list[Check]:
    """Pinched cylinder on rigid diaphragms under displacement control (the path snaps between
    P/Pmax = 0.15 and 0.175): -W_A at the tabulated loads before the snap (0.05, 0.1) and on the
    stiffening branch (0.4 .. 1.0), within 3%."""
    b = ref.SZE_PINCHED_CYLINDER
    model, A, B = pinched_cylinder_model(n, load=b.load["Pmax_octant"])
    res = model.solve_static(steps=steps, method="displacement", control=(A, 2, -w_max))
    w = -res.displacement([A])[:, 0, 2]
    lam = res.load_factors
    tab = b.table
    lf, wref = tab.load_fraction, tab.column("-W_A")
    out = []
    # before the snap the path is monotonic; on the stiffening branch take the last crossing
    for target in (0.05, 0.1, 0.4, 0.6, 0.8, 1.0):
        wr = float(np.interp(target, lf, wref))
        k = np.flatnonzero((lam[:-1] - target) * (lam[1:] - target) <= 0)
        if target < 0.15:
            k = k[w[k] < 36.0]
            k = k[:1]
        else:
            k = k[-1:]
        if k.size == 0:
            out.append(Check("sze_pinched_cylinder", f"-W_A at P/Pmax={target}", float("nan"), wr,
                             float("inf"), 3e-2, b.source + " (load level not reached)"))
            continue
        i = int(k[0])
        t = (target - lam[i]) / (lam[i + 1] - lam[i])
        out.append(_check("sze_pinched_cylinder", f"-W_A at P/Pmax={target}",
                          w[i] + t * (w[i + 1] - w[i]), wr, 3e-2, b.source))
    return out


# ---------------------------------------------------------------------- MacNeal & Harder (1985)
def hemisphere_model(n: int, membrane="assumed"):
    b = ref.MACNEAL_HARDER_HEMISPHERE
    g, m = b.geometry, b.material
    lam = Laminate.isotropic(E=m["E"], nu=m["nu"], density=1.0, thickness=g["t"])
    mesh = meshes.spherical_cap(g["R"], np.radians(g["hole_half_angle_deg"]), 0.5 * np.pi, n, n)
    model = ShellModel(mesh, lam, membrane=membrane)
    s = mesh.node_sets
    model.symmetry(s["az0"], (0.0, 1.0, 0.0))
    model.symmetry(s["az1"], (1.0, 0.0, 0.0))
    model.fix_components([s["hole"][0]], [2])          # the z translation, against rigid motion
    A, Bn = int(s["equator"][0]), int(s["equator"][-1])
    F = b.load["F_quarter_model"]
    model.add_force([A], (F, 0.0, 0.0))
    model.add_force([Bn], (0.0, -F, 0.0))
    return model, A


def hemisphere(meshes_tol=((4, 0.10), (8, 2e-2), (16, 2e-2))) -> list[Check]:
    """Pinched hemisphere with an 18-degree hole, quarter model, linear: u_A within 10% of 0.094
    on the coarse 4 x 4 mesh (membrane locking would give a third of it) and within 2% at 8 x 8
    and 16 x 16."""
    b = ref.MACNEAL_HARDER_HEMISPHERE
    out = []
    for n, tol in meshes_tol:
        model, A = hemisphere_model(n)
        u = model.displacement(model.solve_linear(), [A])[0, 0]
        out.append(_check("hemisphere", f"radial u_A ({n}x{n} quarter)", u, b.value, tol, b.source))
    return out


def hemisphere_convergence(ns=(4, 8, 16, 32)) -> list[tuple[int, int, float, float, float]]:
    """Mesh-convergence table: (n, n_dof, u_A assumed membrane, u_A compatible membrane,
    error of assumed vs 0.094)."""
    rows = []
    for n in ns:
        u = {}
        for membrane in ("assumed", "compatible"):
            model, A = hemisphere_model(n, membrane)
            u[membrane] = float(model.displacement(model.solve_linear(), [A])[0, 0])
        rows.append((n, model.n_dof, u["assumed"], u["compatible"],
                     abs(u["assumed"] - ref.MACNEAL_HARDER_HEMISPHERE.value) / ref.MACNEAL_HARDER_HEMISPHERE.value))
    return rows


CASES = (rigid_body_motion, orientation_invariance, tangent_finite_difference, patch_test,
         membrane_patch_test, t300_reduced_stiffness, navier_plates, sze_cantilever,
         sze_slit_annular_plate, pinched_cylinder_linear, sze_pinched_cylinder, hemisphere)


def run_all(progress=None) -> list[Check]:
    """Run every case; ``progress(name)`` is called before each."""
    out = []
    for case in CASES:
        if progress:
            progress(case.__name__)
        out.extend(case())
    return out
