"""Tests of petalsim.materials and petalsim.laminate against closed-form references.

References (each test says which it uses):
- [TH]    S. W. Tsai, H. T. Hahn, Introduction to Composite Materials, Technomic, 1980.
- [Jones] R. M. Jones, Mechanics of Composite Materials, 2nd ed., Taylor & Francis, 1999:
          ch. 2 (Q, Qbar, the Tsai-Pagano invariants U1..U5) and ch. 4 (A, B, D of
          classical lamination theory).
- [Timo]  S. Timoshenko, S. Woinowsky-Krieger, Theory of Plates and Shells, 1959: isotropic
          plate D = E h^3 / (12 (1 - nu^2)).
Closed forms derived here from the CLT integrals are written out in the comments.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import petalsim as ps
from petalsim.errors import InputError
from petalsim.laminate import Laminate, tsai_wu_index
from petalsim.materials import OrthotropicPly, T300_5208, isotropic_ply, strain_rotation
from petalsim.units import DEG

PLY = T300_5208
T = 0.125e-3  # ply thickness of the F-DST laminate [m] (docs/model.md)
Q = PLY.reduced_stiffness()
Q11, Q22, Q12, Q66 = Q[0, 0], Q[1, 1], Q[0, 1], Q[2, 2]

angles_deg = st.floats(min_value=-360.0, max_value=360.0, allow_nan=False)


def stack(angles_deg, t=T, ply=PLY):
    """Equal plies at ``angles_deg`` (written in degrees here for readability; the API takes rad)."""
    return Laminate([(ply, t, a * DEG) for a in angles_deg])


# ---- materials -----------------------------------------------------------------------------
def test_t300_5208_reduced_stiffness_tsai_hahn():
    # [TH] (T300/5208 ply data): Q11 = 181.8, Q22 = 10.35, Q12 = 2.897, Q66 = 7.17 GPa.
    rtol = 2e-3
    assert Q11 == pytest.approx(181.8e9, rel=rtol)
    assert Q22 == pytest.approx(10.35e9, rel=rtol)
    assert Q12 == pytest.approx(2.897e9, rel=rtol)
    assert Q66 == pytest.approx(7.17e9, rel=rtol)
    assert Q[0, 2] == Q[1, 2] == Q[2, 0] == Q[2, 1] == 0.0
    # Reciprocity nu12 / E1 = nu21 / E2 [Jones ch. 2]
    assert PLY.nu21 / PLY.E2 == pytest.approx(PLY.nu12 / PLY.E1, rel=1e-15)


def test_reduced_stiffness_is_inverse_of_compliance():
    # [Jones ch. 2] S = [[1/E1, -nu12/E1, 0], [-nu12/E1, 1/E2, 0], [0, 0, 1/G12]], Q = S^-1.
    S = np.array(
        [[1 / PLY.E1, -PLY.nu12 / PLY.E1, 0], [-PLY.nu12 / PLY.E1, 1 / PLY.E2, 0], [0, 0, 1 / PLY.G12]]
    )
    np.testing.assert_allclose(Q @ S, np.eye(3), atol=1e-12)


def test_preset_and_shear_stiffness():
    assert PLY.name == "T300/5208" and PLY.density == 1650.0
    assert (PLY.Xt, PLY.Xc, PLY.Yt, PLY.Yc, PLY.S12) == (1500e6, 1500e6, 40e6, 246e6, 68e6)
    np.testing.assert_array_equal(PLY.transverse_shear_stiffness(), [[7.17e9, 0], [0, 3.78e9]])
    with pytest.raises(dataclasses.FrozenInstanceError):
        PLY.E1 = 1.0  # type: ignore[misc]
    assert ps.materials.T300_5208 is PLY


def test_isotropic_ply():
    p = isotropic_ply(70e9, 0.33, 2700.0, name="Al")
    assert p.E1 == p.E2 == 70e9
    assert p.G12 == p.G13 == p.G23 == pytest.approx(70e9 / 2.66, rel=1e-15)
    # isotropic Q [Timo]: E/(1-nu^2) [[1, nu, 0], [nu, 1, 0], [0, 0, (1-nu)/2]]
    c = 70e9 / (1 - 0.33**2)
    np.testing.assert_allclose(
        p.reduced_stiffness(), c * np.array([[1, 0.33, 0], [0.33, 1, 0], [0, 0, 0.335]]), rtol=1e-14
    )
    # ...and invariant under rotation
    np.testing.assert_allclose(p.transformed_stiffness(37 * DEG), p.reduced_stiffness(), rtol=1e-12, atol=1e-3)


# ---- transformation ------------------------------------------------------------------------
def test_qbar_90_swaps_1_and_2():
    # [Jones ch. 2]: at 90 degrees the fibre lies along y, so Qbar11 = Q22, Qbar22 = Q11.
    expect = np.array([[Q22, Q12, 0], [Q12, Q11, 0], [0, 0, Q66]])
    np.testing.assert_allclose(PLY.transformed_stiffness(90 * DEG), expect, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(PLY.transformed_stiffness(0.0), Q)


def test_qbar_45_and_fibre_direction_tension():
    # [Jones ch. 2] explicit Qbar16 at 45 deg: (Q11-Q12-2Q66) m^3 n + (Q12-Q22+2Q66) m n^3
    # with m = n = 1/sqrt(2) -> (Q11 - Q22) / 4 (> 0 for a fibre counter-clockwise from x).
    qb = PLY.transformed_stiffness(45 * DEG)
    assert qb[0, 2] == pytest.approx((Q11 - Q22) / 4, rel=1e-13)
    assert qb[1, 2] == pytest.approx((Q11 - Q22) / 4, rel=1e-13)
    # Physical check of the angle convention: stretch e along the fibre at +45 deg, i.e.
    # exx = eyy = e/2, gamma_xy = e. The fibre-frame state is [e, 0, 0], so
    # s1 = Q11 e, s2 = Q12 e, and Mohr: sxx = syy = (s1 + s2)/2, sxy = (s1 - s2)/2.
    e = 1e-3
    s = qb @ [e / 2, e / 2, e]
    np.testing.assert_allclose(s, [(Q11 + Q12) * e / 2, (Q11 + Q12) * e / 2, (Q11 - Q12) * e / 2], rtol=1e-13)
    np.testing.assert_allclose(strain_rotation(45 * DEG) @ [e / 2, e / 2, e], [e, 0, 0], atol=1e-18)


@settings(max_examples=200, deadline=None)
@given(theta=angles_deg)
def test_qbar_invariants(theta):
    # [Jones ch. 2], Tsai-Pagano invariants with c2 = cos 2t, c4 = cos 4t, s2, s4 sines:
    #   U1 = (3Q11+3Q22+2Q12+4Q66)/8, U2 = (Q11-Q22)/2, U3 = (Q11+Q22-2Q12-4Q66)/8,
    #   U4 = (Q11+Q22+6Q12-4Q66)/8,   U5 = (Q11+Q22-2Q12+4Q66)/8
    #   Qbar11 = U1 + U2 c2 + U3 c4,  Qbar22 = U1 - U2 c2 + U3 c4,  Qbar12 = U4 - U3 c4,
    #   Qbar66 = U5 - U3 c4,  Qbar16 = U2 s2 / 2 + U3 s4,  Qbar26 = U2 s2 / 2 - U3 s4.
    t = math.radians(theta)
    qb = PLY.transformed_stiffness(t)
    u1 = (3 * Q11 + 3 * Q22 + 2 * Q12 + 4 * Q66) / 8
    u2 = (Q11 - Q22) / 2
    u3 = (Q11 + Q22 - 2 * Q12 - 4 * Q66) / 8
    u4 = (Q11 + Q22 + 6 * Q12 - 4 * Q66) / 8
    u5 = (Q11 + Q22 - 2 * Q12 + 4 * Q66) / 8
    c2, c4, s2, s4 = math.cos(2 * t), math.cos(4 * t), math.sin(2 * t), math.sin(4 * t)
    expect = np.array(
        [
            [u1 + u2 * c2 + u3 * c4, u4 - u3 * c4, u2 * s2 / 2 + u3 * s4],
            [u4 - u3 * c4, u1 - u2 * c2 + u3 * c4, u2 * s2 / 2 - u3 * s4],
            [u2 * s2 / 2 + u3 * s4, u2 * s2 / 2 - u3 * s4, u5 - u3 * c4],
        ]
    )
    scale = Q11
    np.testing.assert_allclose(qb, expect, rtol=0, atol=1e-12 * scale)
    # angle-independent combinations
    assert (3 * qb[0, 0] + 3 * qb[1, 1] + 2 * qb[0, 1] + 4 * qb[2, 2]) / 8 == pytest.approx(u1, rel=1e-12)
    assert qb[0, 0] + qb[1, 1] + 2 * qb[0, 1] == pytest.approx(Q11 + Q22 + 2 * Q12, rel=1e-12)
    assert qb[2, 2] - qb[0, 1] == pytest.approx(Q66 - Q12, rel=1e-10)
    # symmetric, positive definite, period 180 deg, mirror symmetry flips the 16/26 terms
    np.testing.assert_allclose(qb, qb.T, rtol=0, atol=1e-12 * scale)
    assert np.all(np.linalg.eigvalsh(qb) > 0)
    np.testing.assert_allclose(PLY.transformed_stiffness(math.radians(theta + 180.0)), qb, rtol=0, atol=1e-10 * scale)
    flip = np.diag([1.0, 1.0, -1.0])
    np.testing.assert_allclose(PLY.transformed_stiffness(-t), flip @ qb @ flip, rtol=0, atol=1e-12 * scale)


def test_qbar_vectorized_over_angles():
    th = np.radians([[0.0, 15.0, 30.0], [45.0, -60.0, 90.0]])
    qb = PLY.transformed_stiffness(th)
    assert qb.shape == (2, 3, 3, 3)
    for i in np.ndindex(th.shape):
        np.testing.assert_array_equal(qb[i], PLY.transformed_stiffness(th[i]))


# ---- A, B, D -------------------------------------------------------------------------------
def test_isotropic_laminate_abd_and_mass():
    # [Timo] plate: A = E h/(1-nu^2) M, D = E h^3/(12(1-nu^2)) M, M = [[1,nu,0],[nu,1,0],[0,0,(1-nu)/2]]
    E, nu, rho, h = 70e9, 0.33, 2700.0, 1.5e-3
    lam = Laminate.isotropic(E, nu, rho, h)
    M = np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])
    np.testing.assert_allclose(lam.A, E * h / (1 - nu**2) * M, rtol=1e-14, atol=0)
    np.testing.assert_allclose(lam.D, E * h**3 / (12 * (1 - nu**2)) * M, rtol=1e-13, atol=0)
    np.testing.assert_allclose(lam.B, 0.0, atol=1e-12 * np.abs(lam.A).max() * h)
    assert lam.abd.shape == (6, 6)
    np.testing.assert_array_equal(lam.abd[:3, :3], lam.A)
    np.testing.assert_array_equal(lam.abd[3:, 3:], lam.D)
    np.testing.assert_array_equal(lam.abd[:3, 3:], lam.B)
    np.testing.assert_array_equal(lam.abd[3:, :3], lam.B)
    assert lam.thickness == h and lam.n_ply == 1
    np.testing.assert_array_equal(lam.z_interfaces, [-h / 2, h / 2])
    assert lam.areal_density == pytest.approx(rho * h, rel=1e-15)
    assert lam.first_moment_density == pytest.approx(0.0, abs=1e-15 * rho * h**2)
    assert lam.rotary_inertia_density == pytest.approx(rho * h**3 / 12, rel=1e-14)


def test_fdst_laminate_mass_and_interfaces():
    # docs/model.md: 16 plies x 0.125 mm, 1650 kg/m^3 -> h = 2 mm, 3.3 kg/m^2.
    lam = stack([90.0] * 16)
    assert lam.thickness == pytest.approx(2.0e-3, rel=1e-14)
    assert lam.areal_density == pytest.approx(3.3, rel=1e-14)
    z = lam.z_interfaces
    assert z.shape == (17,) and z[0] == -1e-3 and z[-1] == 1e-3
    np.testing.assert_allclose(np.diff(z), T, rtol=1e-12)
    # all plies along y: A = Qbar(90) h, D = Qbar(90) h^3 / 12
    np.testing.assert_allclose(lam.A, PLY.transformed_stiffness(90 * DEG) * 2e-3, rtol=1e-13)
    np.testing.assert_allclose(lam.D, PLY.transformed_stiffness(90 * DEG) * 8e-9 / 12, rtol=1e-12)
    assert lam.ply_Qbar.shape == (16, 3, 3)


def test_two_density_mass_moments():
    # int rho z dz over z in [-t, 0] (rho_a) and [0, t] (rho_b) = (rho_b - rho_a) t^2 / 2;
    # int rho z^2 dz = (rho_a + rho_b) t^3 / 3.
    t = 0.4e-3
    a = isotropic_ply(70e9, 0.3, 2700.0)
    b = isotropic_ply(200e9, 0.3, 7800.0)
    lam = Laminate([(a, t, 0.0), (b, t, 0.0)])
    assert lam.areal_density == pytest.approx((2700 + 7800) * t, rel=1e-14)
    assert lam.first_moment_density == pytest.approx((7800 - 2700) * t**2 / 2, rel=1e-12)
    assert lam.rotary_inertia_density == pytest.approx((2700 + 7800) * t**3 / 3, rel=1e-12)


def test_symmetric_laminate_has_no_coupling():
    # [Jones ch. 4]: B = 0 for a laminate symmetric in material, angle and thickness.
    lam = stack([0, 45, -45, 90, 90, -45, 45, 0])
    scale = np.abs(lam.A).max() * lam.thickness
    np.testing.assert_allclose(lam.B, 0.0, atol=1e-13 * scale)
    # balanced (+45 and -45 of equal thickness): A16 = A26 = 0
    np.testing.assert_allclose(lam.A[[0, 1], [2, 2]], 0.0, atol=1e-13 * np.abs(lam.A).max())


def test_antisymmetric_cross_ply_coupling():
    # [0/90], ply 0 (bottom, 0 deg) in z in [-t, 0], ply 1 (90 deg) in [0, t], h = 2t.
    # B = 1/2 sum Qbar_k (z_{k+1}^2 - z_k^2) = t^2/2 (Qbar(90) - Qbar(0)), so
    #   B11 = -(Q11 - Q22) t^2 / 2 = -(Q11 - Q22) h^2 / 8,  B22 = +(Q11 - Q22) h^2 / 8,
    #   B12 = B66 = B16 = B26 = 0                                        [Jones ch. 4]
    # and A = (Q(0) + Q(90)) h/2, D = (Q(0) + Q(90)) h^3/24.
    lam = stack([0, 90])
    h = 2 * T
    b11 = -(Q11 - Q22) * h**2 / 8
    B = lam.B
    assert B[0, 0] == pytest.approx(b11, rel=1e-12)
    assert B[1, 1] == pytest.approx(-b11, rel=1e-12)
    np.testing.assert_allclose(B[[0, 0, 1, 2], [1, 2, 2, 2]], 0.0, atol=1e-12 * abs(b11))
    q0, q90 = PLY.transformed_stiffness(0.0), PLY.transformed_stiffness(90 * DEG)
    np.testing.assert_allclose(lam.A, (q0 + q90) * h / 2, rtol=1e-13)
    np.testing.assert_allclose(lam.D, (q0 + q90) * h**3 / 24, rtol=1e-12)
    # reversing the stack (90 at the bottom) flips the sign of B
    np.testing.assert_allclose(stack([90, 0]).B, -B, rtol=1e-12, atol=1e-12 * abs(b11))


def test_angle_ply_laminates():
    # With m = n = 1/sqrt(2): Qbar16(+-45) = Qbar26(+-45) = +-(Q11 - Q22)/4 (see above).
    q16 = (Q11 - Q22) / 4
    # Symmetric [+45/-45/-45/+45], plies of thickness t, z from -2t to 2t [Jones ch. 4]:
    #   A16 = A26 = 0, B = 0 and D16 = 1/3 q16 [(-t)^3 - (-2t)^3 - (0 - (-t)^3) - t^3 + (2t)^3 - t^3]
    #       = 1/3 q16 (7 - 1 - 1 + 7) t^3 = 4 q16 t^3 = (Q11 - Q22) t^3  (= D26).
    lam = stack([45, -45, -45, 45])
    aref = np.abs(lam.A).max()
    np.testing.assert_allclose(lam.A[[0, 1], [2, 2]], 0.0, atol=1e-13 * aref)
    np.testing.assert_allclose(lam.B, 0.0, atol=1e-13 * aref * lam.thickness)
    assert lam.D[0, 2] == pytest.approx((Q11 - Q22) * T**3, rel=1e-12)
    assert lam.D[1, 2] == pytest.approx((Q11 - Q22) * T**3, rel=1e-12)
    # Antisymmetric two-ply [+45/-45] (+45 at the bottom, z in [-t, 0]; -45 in [0, t]):
    #   A16 = A26 = 0; D16 = t^3/3 (q16 - q16) = 0; B16 = 1/2 (-t^2 q16 - t^2 q16) = -q16 t^2.
    # (Here D16 vanishes and the 16 coupling appears in B; D16 != 0 needs the symmetric stack.)
    lam2 = stack([45, -45])
    aref2 = np.abs(lam2.A).max()
    np.testing.assert_allclose(lam2.A[[0, 1], [2, 2]], 0.0, atol=1e-13 * aref2)
    np.testing.assert_allclose(lam2.D[[0, 1], [2, 2]], 0.0, atol=1e-13 * np.abs(lam2.D).max())
    assert lam2.B[0, 2] == pytest.approx(-q16 * T**2, rel=1e-12)
    assert lam2.B[1, 2] == pytest.approx(-q16 * T**2, rel=1e-12)
    np.testing.assert_allclose(lam2.B[[0, 0, 1, 2], [0, 1, 1, 2]], 0.0, atol=1e-12 * q16 * T**2)


def test_arrays_are_read_only():
    lam = stack([0, 90])
    for a in (lam.A, lam.B, lam.D, lam.abd, lam.ply_Qbar, lam.z_interfaces):
        with pytest.raises(ValueError):
            a[..., 0] = 1.0


# ---- ply-wise recovery ---------------------------------------------------------------------
def test_cross_ply_pure_tension():
    # eps0 = [e, 0, 0]: in the 0-deg ply the fibre frame is the laminate frame, so
    # s1 = Q11 e, s2 = Q12 e; in the 90-deg ply e1 = 0, e2 = e: s1 = Q12 e, s2 = Q22 e.
    e = 1e-3
    lam = stack([0, 90, 90, 0])
    s = lam.ply_stresses([e, 0, 0], [0, 0, 0])
    assert s.shape == (4, 2, 3)
    for k in (0, 3):
        np.testing.assert_allclose(s[k], [[Q11 * e, Q12 * e, 0]] * 2, rtol=1e-12, atol=1e-6)
    for k in (1, 2):
        np.testing.assert_allclose(s[k], [[Q12 * e, Q22 * e, 0]] * 2, rtol=1e-12, atol=1e-6)
    eps = lam.ply_strains([e, 0, 0], [0, 0, 0])
    np.testing.assert_allclose(eps[1], [[0, e, 0]] * 2, atol=1e-18)
    # laminate frame: every ply sees exx = e; stresses are Qbar_k eps
    np.testing.assert_allclose(lam.ply_strains([e, 0, 0], [0, 0, 0], frame="laminate"), [[[e, 0, 0]] * 2] * 4)
    sl = lam.ply_stresses([e, 0, 0], [0, 0, 0], frame="laminate")
    np.testing.assert_allclose(sl[1, 0], [Q22 * e, Q12 * e, 0], rtol=1e-12, atol=1e-6)


def test_pure_curvature_linear_through_thickness():
    # eps(z) = z kappa: at the bottom face (z = -h/2) s = -h/2 Qbar_0 kappa and at the top face
    # (z = +h/2) s = +h/2 Qbar_top kappa; laminate-frame strains are continuous at interfaces.
    lam = stack([0, 30, -60, 90])
    h = lam.thickness
    kappa = np.array([2.0, -0.5, 0.7])  # [1/m]
    s = lam.ply_stresses([0, 0, 0], kappa, frame="laminate")
    np.testing.assert_allclose(s[0, 0], -h / 2 * lam.ply_Qbar[0] @ kappa, rtol=1e-12)
    np.testing.assert_allclose(s[-1, 1], h / 2 * lam.ply_Qbar[-1] @ kappa, rtol=1e-12)
    e = lam.ply_strains([0, 0, 0], kappa, frame="laminate")
    np.testing.assert_allclose(e[:-1, 1], e[1:, 0], rtol=0, atol=1e-18)
    np.testing.assert_allclose(e[..., :], lam.z_faces[..., None] * kappa, rtol=1e-14, atol=1e-20)

    # Isotropic plate in pure bending [Timo]: M = D kappa and the face stress is 6 M / h^2.
    iso = Laminate.isotropic(70e9, 0.3, 2700.0, 2e-3)
    k = np.array([1.0, 0.0, 0.0])
    m11 = (iso.abd @ np.r_[0, 0, 0, k])[3]
    s_top = iso.ply_stresses([0, 0, 0], k)[0, 1, 0]
    assert s_top == pytest.approx(6 * m11 / 2e-3**2, rel=1e-12)
    assert iso.ply_stresses([0, 0, 0], k)[0, 0, 0] == pytest.approx(-s_top, rel=1e-12)


def _resultants(lam, s):
    """Exact N, M from ply stresses linear in z: for a ply [a, b] with face values s_a, s_b,
    int s dz = (b - a)(s_a + s_b)/2 and int s z dz = (b - a)/6 [s_a (2a + b) + s_b (a + 2b)]."""
    a, b = lam.z_faces[:, 0, None], lam.z_faces[:, 1, None]
    sa, sb = s[..., 0, :], s[..., 1, :]
    n = ((b - a) * (sa + sb) / 2).sum(axis=-2)
    m = ((b - a) / 6 * (sa * (2 * a + b) + sb * (a + 2 * b))).sum(axis=-2)
    return np.concatenate([n, m], axis=-1)


def test_resultants_from_ply_stresses_match_abd():
    # CLT definitions N = int s dz, M = int s z dz [Jones ch. 4], integrated exactly per ply.
    rng = np.random.default_rng(7)
    al = isotropic_ply(70e9, 0.33, 2700.0)
    lam = Laminate(
        [(PLY, 0.1e-3, 30 * DEG), (al, 0.3e-3, 0.0), (PLY, 0.125e-3, -60 * DEG), (PLY, 0.2e-3, 45 * DEG),
         (PLY, 0.125e-3, 90 * DEG)]
    )
    eps0 = rng.normal(scale=1e-3, size=(6, 3))
    kappa = rng.normal(scale=1.0, size=(6, 3))
    s = lam.ply_stresses(eps0, kappa, frame="laminate")
    got = _resultants(lam, s)
    want = np.einsum("ij,nj->ni", lam.abd, np.concatenate([eps0, kappa], axis=-1))
    for g, w in zip(got, want):
        np.testing.assert_allclose(g[:3], w[:3], rtol=1e-12, atol=1e-12 * np.abs(w[:3]).max())
        np.testing.assert_allclose(g[3:], w[3:], rtol=1e-12, atol=1e-12 * np.abs(w[3:]).max())
    # fibre-frame stresses rotate back to the laminate frame with T_e^T (see strain_rotation)
    sf = lam.ply_stresses(eps0, kappa)
    back = np.einsum("kji,...kpj->...kpi", strain_rotation(lam.angles), sf)
    np.testing.assert_allclose(back, s, rtol=1e-12, atol=1e-12 * np.abs(s).max())


def test_recovery_broadcasts_over_leading_axes():
    lam = stack([0, 45, 90])
    rng = np.random.default_rng(3)
    eps0 = rng.normal(scale=1e-3, size=(4, 5, 3))
    kappa = rng.normal(size=(3,))
    s = lam.ply_stresses(eps0, kappa)
    assert s.shape == (4, 5, 3, 2, 3)
    assert lam.ply_strains(eps0, kappa, frame="laminate").shape == (4, 5, 3, 2, 3)
    assert lam.failure_indices(eps0, kappa).shape == (4, 5, 3, 2)
    np.testing.assert_array_equal(s[2, 1], lam.ply_stresses(eps0[2, 1], kappa))


# ---- Tsai-Wu -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "stress",
    [[1500e6, 0, 0], [-1500e6, 0, 0], [0, 40e6, 0], [0, -246e6, 0], [0, 0, 68e6], [0, 0, -68e6]],
    ids=["Xt", "-Xc", "Yt", "-Yc", "S12", "-S12"],
)
def test_tsai_wu_uniaxial_strengths_give_one(stress):
    # [TH]: F1 = 1/Xt - 1/Xc, F11 = 1/(Xt Xc): at s1 = Xt, F = 1 - Xt/Xc + Xt/Xc = 1 (same for
    # -Xc, Yt, -Yc and |t12| = S12).
    assert tsai_wu_index(stress, PLY) == pytest.approx(1.0, rel=1e-12)


def test_tsai_wu_zero_and_combined_state():
    assert tsai_wu_index([0.0, 0.0, 0.0], PLY) == 0.0
    # hand-evaluated combined state s = (300, 10, 20) MPa for T300/5208, with F12 = -1/2
    # sqrt(F11 F22) [TH]; in MPa units: F1 = 0, F2 = 1/40 - 1/246, F11 = 1/1500^2,
    # F22 = 1/(40*246), F66 = 1/68^2.
    f2 = 1 / 40 - 1 / 246
    f11, f22, f66 = 1 / 1500**2, 1 / (40 * 246), 1 / 68**2
    f12 = -0.5 * math.sqrt(f11 * f22)
    want = f2 * 10 + f11 * 300**2 + f22 * 10**2 + f66 * 20**2 + 2 * f12 * 300 * 10
    assert tsai_wu_index([300e6, 10e6, 20e6], PLY) == pytest.approx(want, rel=1e-12)
    # vectorized
    out = tsai_wu_index(np.zeros((2, 4, 3)), PLY)
    assert out.shape == (2, 4) and np.all(out == 0)


def test_laminate_failure_indices_uniaxial_fibre_stress():
    # eps0 = S [Xt, 0, 0] (S = Q^-1) puts s1 = Xt, s2 = t12 = 0 in a 0-deg ply -> F = 1;
    # the 90-deg ply of the same stack sees e2 = eps0[0] and its own index.
    eps0 = np.linalg.solve(Q, [PLY.Xt, 0.0, 0.0])
    lam = stack([0, 90, 0])
    F = lam.failure_indices(eps0, np.zeros(3))
    assert F.shape == (3, 2)
    np.testing.assert_allclose(F[[0, 2]], 1.0, rtol=1e-12)
    s90 = PLY.reduced_stiffness() @ [eps0[1], eps0[0], 0.0]
    np.testing.assert_allclose(F[1], tsai_wu_index(s90, PLY), rtol=1e-12)
    np.testing.assert_array_equal(lam.failure_indices(np.zeros(3), np.zeros(3)), 0.0)


def test_tsai_wu_needs_strengths():
    iso = isotropic_ply(70e9, 0.3, 2700.0, name="Al")
    with pytest.raises(InputError, match="Xt") as e:
        tsai_wu_index([1.0, 0, 0], iso)
    assert "\n" not in str(e.value)
    lam = Laminate([(PLY, T, 0.0), (iso, T, 0.0)])
    with pytest.raises(InputError, match="laminate ply 1") as e:
        lam.failure_indices(np.zeros(3), np.zeros(3))
    assert "\n" not in str(e.value)


# ---- input validation ----------------------------------------------------------------------
GOOD = dict(E1=181e9, E2=10.3e9, G12=7.17e9, G13=7.17e9, G23=3.78e9, nu12=0.28, density=1650.0)


@pytest.mark.parametrize(
    "field, value",
    [
        ("E1", 0.0),
        ("E1", -181e9),
        ("E2", -1.0),
        ("E2", float("nan")),
        ("G12", 0.0),
        ("G13", float("inf")),
        ("G23", -3.0),
        ("nu12", 4.5),  # sqrt(E1/E2) = 4.19
        ("nu12", -4.5),
        ("nu12", float("nan")),
        ("density", 0.0),
        ("density", "heavy"),
        ("Xt", -1.0),
        ("S12", float("nan")),
    ],
)
def test_bad_ply_input(field, value):
    with pytest.raises(InputError) as e:
        OrthotropicPly(**{**GOOD, field: value})
    msg = str(e.value)
    assert isinstance(e.value, ValueError)
    assert f"ply.{field}" in msg and "\n" not in msg
    assert repr(value) in msg or str(value) in msg


def test_nu12_message_states_range():
    with pytest.raises(InputError, match=r"ply\.nu12: must satisfy \|nu12\| < sqrt\(E1/E2\) = 4\.19"):
        OrthotropicPly(**{**GOOD, "nu12": 4.5})
    assert OrthotropicPly(**{**GOOD, "nu12": 4.19}).nu12 == 4.19  # just inside


def test_ply_error_message_format():
    with pytest.raises(InputError, match=r"^ply\.E2: must be > 0, got -1\.0$"):
        OrthotropicPly(**{**GOOD, "E2": -1.0})


@pytest.mark.parametrize(
    "plies, where",
    [
        ([], "laminate plies"),
        (None, "laminate plies"),
        ([(PLY, 0.0, 0.0)], "laminate ply 0 (0 = bottom) thickness"),
        ([(PLY, T, 0.0), (PLY, T, 0.0), (PLY, -1e-3, 90 * DEG)], "laminate ply 2 (0 = bottom) thickness"),
        ([(PLY, float("nan"), 0.0)], "laminate ply 0 (0 = bottom) thickness"),
        ([(PLY, T, 0.0), (PLY, T, float("nan"))], "laminate ply 1 (0 = bottom) angle"),
        ([(PLY, T, float("inf"))], "laminate ply 0 (0 = bottom) angle"),
        ([("T300", T, 0.0)], "laminate ply 0 (0 = bottom) ply"),
        ([(PLY, T)], "laminate ply 0 (0 = bottom)"),
    ],
)
def test_bad_laminate_input(plies, where):
    with pytest.raises(InputError) as e:
        Laminate(plies)
    msg = str(e.value)
    assert msg.startswith(where) and "\n" not in msg


@pytest.mark.parametrize(
    "args, field",
    [
        ((0.0, 0.3, 2700.0, 1e-3), "isotropic_ply.E"),
        ((70e9, 0.5, 2700.0, 1e-3), "isotropic_ply.nu"),
        ((70e9, -1.0, 2700.0, 1e-3), "isotropic_ply.nu"),
        ((70e9, float("nan"), 2700.0, 1e-3), "isotropic_ply.nu"),
        ((70e9, 0.3, -1.0, 1e-3), "isotropic_ply.density"),
        ((70e9, 0.3, 2700.0, 0.0), "laminate ply 0 (0 = bottom) thickness"),
    ],
)
def test_bad_isotropic_input(args, field):
    with pytest.raises(InputError) as e:
        Laminate.isotropic(*args)
    assert str(e.value).startswith(field) and "\n" not in str(e.value)


def test_bad_recovery_input():
    lam = stack([0, 90])
    with pytest.raises(InputError, match="laminate eps0"):
        lam.ply_stresses(np.zeros(2), np.zeros(3))
    with pytest.raises(InputError, match="laminate eps0/kappa"):
        lam.ply_stresses(np.zeros((4, 3)), np.zeros((5, 3)))
    with pytest.raises(InputError, match="laminate frame"):
        lam.ply_strains(np.zeros(3), np.zeros(3), frame="global")
    with pytest.raises(InputError, match="tsai_wu_index stress_fibre"):
        tsai_wu_index(np.zeros(2), PLY)


def test_public_api():
    assert ps.Laminate is Laminate
    assert ps.materials.T300_5208 is T300_5208
    assert repr(stack([0, 90, 90, 0])) == "Laminate([0/90/90/0] deg of T300/5208, h = 0.5 mm)"


def test_angles_are_radians():
    # the API takes and returns ply angles in rad; pi/2 (or 90 * DEG) is exactly a 90-degree ply
    lam = Laminate([(PLY, T, 0.0), (PLY, T, np.pi / 2)])
    np.testing.assert_array_equal(lam.angles, [0.0, np.pi / 2])
    assert lam.plies[1][2] == np.pi / 2
    np.testing.assert_array_equal(lam.ply_Qbar[1], PLY.transformed_stiffness(90 * DEG))
    assert lam.A[0, 2] == lam.A[1, 2] == 0.0          # right angles snap: no Qbar16/26 round-off
