"""Drive laws and input shapers against closed forms.

References: the cam rises' boundary values (Norton 2009, ch. 3); Singer & Seering (1990): a ZV
shaper tuned to an undamped mode leaves it at rest, a ZVD one keeps its residual small over a
band (V(f) = |cos(pi f / (2 f0))|^2 for the undamped ZVD); the residual of a base-excited
oscillator after a move, |int theta'' e^(i w t) dt| / w (Duhamel), and the same oscillator
integrated by petalsim's multibody engine (a driven bracket carrying a rigid petal on a
torsional spring).
"""
import math
import warnings

import numpy as np
import pytest
from scipy.integrate import IntegrationWarning, quad

import petalsim as ps
from petalsim.errors import InputError
from petalsim.fdst.drive_laws import RISES, DriveLaw, rise, shaper
from petalsim.fdst.presets import get_preset
from petalsim.fdst.scenario import servo_breakpoints, servo_motion
from petalsim.solvers import NewtonOptions

TH0 = math.radians(85.0)


@pytest.mark.parametrize("name", RISES)
def test_rises_start_and_end_at_rest_and_their_derivatives_are_consistent(name):
    for tau in (0.0, 1.0):
        s, v, a = rise(name, tau)
        assert (s, v, a) == (float(tau), 0.0, 0.0)
    eps = 1e-7
    for tau in np.linspace(0.01, 0.99, 37):
        s, v, a = rise(name, tau)
        sp, vp, _ = rise(name, tau + eps)
        sm, vm, _ = rise(name, tau - eps)
        assert (sp - sm) / (2 * eps) == pytest.approx(v, abs=1e-7)
        assert (vp - vm) / (2 * eps) == pytest.approx(a, abs=1e-6)
    # continuous acceleration at both ends: zero there for every rise
    assert abs(rise(name, 1e-6)[2]) < 1e-4 and abs(rise(name, 1 - 1e-6)[2]) < 1e-4
    if name == "poly4567":     # zero jerk at both ends too: a'' ~ tau^2 near 0
        assert abs(rise(name, 1e-3)[2]) < 1e-3


@pytest.mark.parametrize("kind", ["zv", "zvd", "ei"])
@pytest.mark.parametrize("base", RISES)
def test_shaped_law_reaches_its_end_exactly_at_its_duration(kind, base):
    law = DriveLaw(base, 5.0, shaper(kind, 1.7, 0.02))
    s, v, a = law(5.0)
    assert s == pytest.approx(1.0, abs=1e-15) and abs(v) < 1e-15 and abs(a) < 1e-15
    assert law(0.0) == (0.0, 0.0, 0.0)
    ts = np.linspace(0.0, 5.0, 2001)
    sv = np.array([law(t)[0] for t in ts])
    assert np.all(np.diff(sv) >= -1e-15)                  # monotone: the hinge never turns back
    assert law.breakpoints()[0] == 0.0 and law.breakpoints()[-1] == pytest.approx(5.0, abs=1e-12)


def test_shaper_amplitudes_and_residual_closed_forms():
    for kind in ("zv", "zvd", "ei"):
        sh = shaper(kind, 2.0, 0.05)
        assert sum(sh.amplitudes) == pytest.approx(1.0, abs=1e-15)
    assert shaper("zv", 2.0).residual(2.0) < 1e-15
    assert shaper("zv", 2.0, 0.1).residual(2.0, 0.1) < 1e-15
    assert shaper("zvd", 2.0, 0.1).residual(2.0, 0.1) < 1e-15
    assert shaper("ei", 2.0).residual(2.0) == pytest.approx(0.05, abs=1e-12)
    for f in (1.6, 1.8, 2.2, 2.4):       # undamped ZVD: V = cos^2(pi f / (2 f0))
        assert shaper("zvd", 2.0).residual(f) == pytest.approx(math.cos(math.pi * f / 4.0) ** 2, abs=1e-12)


def residual_amplitude(law: DriveLaw, f: float) -> float:
    """Amplitude [rad] of x = phi - theta left after the law on a petal tied to the driven hinge
    by an undamped torsional spring of natural frequency f: x'' + w^2 x = -theta'' (Duhamel)."""
    w = 2 * math.pi * f
    knots = law.breakpoints()
    re = im = 0.0
    with warnings.catch_warnings():      # quad's round-off notice at 1e-14: the parts cancel to it
        warnings.simplefilter("ignore", IntegrationWarning)
        for a, b in zip(knots[:-1], knots[1:]):
            re += quad(lambda t: TH0 * law(t)[2] * math.cos(w * t), a, b, epsabs=1e-14, epsrel=1e-12, limit=200)[0]
            im += quad(lambda t: TH0 * law(t)[2] * math.sin(w * t), a, b, epsabs=1e-14, epsrel=1e-12, limit=200)[0]
    return math.hypot(re, im) / w


def test_zv_leaves_the_tuned_mode_at_rest_and_zvd_tolerates_a_frequency_error():
    f0, T = 4.0, 5.6667
    plain = DriveLaw("cycloidal", T)
    ref = residual_amplitude(plain, f0)
    assert ref > 1e-5                              # the unshaped law leaves this mode ringing
    zv = DriveLaw("cycloidal", T, shaper("zv", f0))
    assert residual_amplitude(zv, f0) < 1e-3 * ref
    zvd = DriveLaw("cycloidal", T, shaper("zvd", f0))
    base = DriveLaw("cycloidal", zvd.base_duration)    # the unshaped command (Singer & Seering)
    for f in (0.9 * f0, 1.1 * f0):                 # a 10% error in the frequency
        assert residual_amplitude(zvd, f) < 0.05 * residual_amplitude(base, f)
    # the convolution theorem: shaped residual = base rise's residual x the shaper's V(f)
    for f in (3.3, 4.4):
        assert residual_amplitude(zvd, f) == pytest.approx(
            residual_amplitude(base, f) * shaper("zvd", f0).residual(f), rel=1e-6)


def test_engine_keeps_the_shaped_petal_at_rest():
    """A bracket driven by the ZV-shaped law about a revolute to ground carries a rigid petal on a
    second revolute with an undamped torsional spring (4 Hz): petalsim's integrator leaves it
    at rest to 1e-3 of the unshaped law's residual (1.4e-4 at dt = 1 ms), which matches the
    closed form to 1% (0.2%)."""
    f0, T, J = 4.0, 2.3, 0.0134
    k = J * (2 * math.pi * f0) ** 2

    def residual_of(law):
        s = ps.System(gravity=None)
        br = s.add_rigid_body(0.2, np.diag([1e-4, 1e-4, 1e-4]), (0.0, 0.0, 0.0))
        petal = s.add_rigid_body(0.3, np.diag([J, J, J]), (0.0, 0.0, 0.0))
        drive = s.add_revolute(s.ground, br, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
        spring = s.add_revolute(br, petal, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
        s.add_servo(drive, lambda t: TH0 * law(t)[0], lambda t: TH0 * law(t)[1], lambda t: TH0 * law(t)[2],
                    breakpoints=list(law.breakpoints()))
        s.add_torsional_spring_damper(spring, stiffness=k, damping=0.0, target_angle=0.0)
        out = s.simulate(T + 0.6, 1e-3, rho_inf=0.9, output_every=1,
                         newton=NewtonOptions(tol=1e-12, factorization_cost=30.0))
        x = out.joint_angle(spring)[out.time > T + 1e-9]
        return 0.5 * (x.max() - x.min())

    plain = DriveLaw("cycloidal", T)
    r_plain = residual_of(plain)
    assert r_plain == pytest.approx(residual_amplitude(plain, f0), rel=1e-2)
    assert residual_of(DriveLaw("cycloidal", T, shaper("zv", f0))) < 1e-3 * r_plain


def test_scenario_laws_and_their_checks():
    sc = get_preset("servo")
    T = sc.servo.duration
    for law in ("poly345", "poly4567"):
        s = sc.updated({"servo": {"law": law}}).servo
        assert servo_motion(s, TH0, T) == (0.0, 0.0, 0.0)
        th, v, a = servo_motion(s, TH0, 0.5 * T)
        assert th == pytest.approx(0.5 * TH0, abs=1e-12)          # symmetric rises: half-way at T/2
        assert servo_breakpoints(s, TH0) == (0.0, T)
    shaped = sc.updated({"servo": {"shaper": "zvd", "shaper_frequency": 4.2}}).servo
    bp = servo_breakpoints(shaped, TH0)
    assert len(bp) == 6 and bp[-1] == pytest.approx(T, abs=1e-12)
    assert servo_motion(shaped, TH0, T - 1e-9)[0] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(InputError, match=r"servo\.shaper: shapes a smooth rise"):
        sc.updated({"servo": {"law": "constant-rate", "shaper": "zv"}})
    with pytest.raises(InputError, match=r"servo\.duration: must exceed the zvd shaper's length"):
        sc.updated({"servo": {"shaper": "zvd", "shaper_frequency": 0.1}})
    with pytest.raises(InputError, match=r"servo\.shaper_frequency"):
        sc.updated({"servo": {"shaper": "zv", "shaper_frequency": -1.0}})
