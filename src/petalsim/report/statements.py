"""The paper's statements (as listed in ``docs/model.md``) against petalsim's numbers, and the hand
estimates (:mod:`petalsim.fdst.estimates`) that explain where they part.

:func:`compare` returns one :class:`Statement` per entry of :data:`STATEMENTS`: the quantity,
what the paper reports, what petalsim computes, and one sentence, with a number, where they
differ (or that they agree).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..fdst import estimates as E
from ..fdst.summary import peak_time

__all__ = ["STATEMENTS", "HEADER", "Statement", "compare", "estimates_table"]

HEADER = ("quantity", "the paper", "petalsim", "where they differ")

#: (key, quantity, what the paper reports)
STATEMENTS = (
    ("elastic-rate-peak", "peak deployment rate, elastic hinge (Fig. 12)", "about 180 deg/s, at the start"),
    ("elastic-rate-zero", "deployment rate back to zero, elastic hinge (Fig. 12)", "after about 4 s"),
    ("servo-law", "deployment rate, servo (Fig. 12)", "sinusoidal, from 0 back to 0 over about 0-5 s; 15 deg/s"),
    ("q0-elastic", "Q0 z-deformation, elastic hinge (Fig. 14)", "up to +-0.05 mm"),
    ("jq0-elastic", "JQ0 z-deformation, elastic hinge (Fig. 15)", "up to +-0.4 mm"),
    ("jq0-servo", "JQ0 z-deformation, servo (Fig. 15)", "about +-0.001 mm"),
    ("q0-drives", "Q0 deformation, servo against elastic hinge (Fig. 14)", "far smaller with the servo"),
    ("methods", "Q0 by the three methods (Fig. 10)", "the curved ANCF shell is the accurate model; the flat plate is not"),
    ("pointing-order", "pointing deviation across strategies (Fig. 21)", "far greater for A1 alone than for a symmetric pair or four"),
    ("z-order", "z-displacement of mirror center and satellite (Fig. 22)", "grows with the number of petals deployed together"),
)


@dataclass(frozen=True)
class Statement:
    key: str
    quantity: str
    paper: str
    petalsim: str
    differ: str

    def cells(self) -> list[str]:
        return [self.quantity, self.paper, self.petalsim, self.differ]

    def as_dict(self) -> dict:
        return asdict(self)


DEG, MM, UM = math.degrees(1.0), 1e3, 1e6


def _settle_time(ds, petal="A1", tol=math.radians(1.0)) -> float:
    """First time after which |opening rate| stays below ``tol`` (NaN: not by the end)."""
    w = np.abs(np.asarray(ds["opening_rate"].sel(petal=petal).values, float))
    t = np.asarray(ds["time"].values, float)
    above = np.flatnonzero(w > tol)
    if above.size == 0:
        return 0.0
    if above[-1] == len(w) - 1:
        return math.nan
    return float(t[above[-1] + 1])


def estimates_table(sc, runs) -> dict:
    """The hand estimates of the elastic hinge and the servo for petal A1 of ``sc``, beside the
    simulated peaks: ``{"rows": [[quantity, value]], "values": {...}, "text": paragraph}``."""
    p = E.petal_on_bracket(sc)
    rigid = E.rigid_hinge(sc, p)
    mode = E.hinge_with_mode(sc, p, t_end=0.3)
    e = sc.elastic
    th0 = sc.petals.A1.fold_angle
    torque0 = e.stiffness * (th0 + e.free_angle_offset)
    tau_damper = p.inertia / e.damping
    zeta = e.damping / (2.0 * math.sqrt(e.stiffness * p.inertia))
    qs_elastic = p.q0_per_alpha * rigid.peak_accel
    a_servo = E.servo_peak_accel(sc)
    qs_servo = p.q0_per_alpha * a_servo
    q0_el, t_el = peak_time(runs["elastic-hinge"], "q0_deformation", petal="A1")
    q0_sv, t_sv = peak_time(runs["servo"], "q0_deformation", petal="A1")
    target_q0 = 0.05e-3
    alpha_paper = target_q0 / abs(p.q0_per_alpha)
    f_paper = E.frequency_for_peak_q0(sc, p, target_q0)
    pre = E.preload_for_peak_rate(sc, p, math.radians(180.0))
    c180 = E.damping_for_peak_rate(sc, p, math.radians(180.0))
    v = dict(mass=p.mass, inertia=p.inertia, f1=p.frequency, period=1.0 / p.frequency,
             start_torque=torque0, damper_time=tau_damper, damping_ratio=zeta,
             rigid_peak_rate=rigid.peak_rate, rigid_peak_time=rigid.peak_time, rigid_peak_accel=rigid.peak_accel,
             q0_per_alpha=abs(p.q0_per_alpha), quasi_static_q0_elastic=abs(qs_elastic),
             one_mode_q0_elastic=mode["peak_q0"], one_mode_time=mode["peak_time"],
             simulated_q0_elastic=q0_el, simulated_q0_elastic_time=t_el,
             servo_peak_accel=a_servo, quasi_static_q0_servo=abs(qs_servo), simulated_q0_servo=q0_sv,
             simulated_q0_servo_time=t_sv, alpha_for_paper_q0=alpha_paper,
             time_to_180_at_that_alpha=math.radians(180.0) / alpha_paper, f1_for_paper_q0=f_paper,
             preload_for_180=pre, damping_for_180=c180)
    rows = [
        ["petal A1 on its bracket: mass, inertia about the hinge", f"{p.mass:.4f} kg, {p.inertia:.5f} kg m^2"],
        ["first frequency clamped on the bracket (period)", f"{p.frequency:.3f} Hz ({1e3 / p.frequency:.0f} ms)"],
        ["Q0 per unit hinge acceleration, quasi-static (inertial load -alpha M a1 on the clamped petal)",
         f"{abs(p.q0_per_alpha) * MM:.4f} mm per rad/s^2"],
        ["elastic hinge: start torque K (theta_free), damping ratio of the rigid swing, damper time J / c",
         f"{torque0:.3f} N m, {zeta:.2f}, {tau_damper * 1e3:.1f} ms"],
        ["rigid petal on the elastic hinge: peak rate (when), peak acceleration",
         f"{rigid.peak_rate * DEG:.1f} deg/s ({rigid.peak_time:.3f} s), {rigid.peak_accel:.1f} rad/s^2"],
        ["Q0, elastic hinge: quasi-static (peak acceleration x Q0 per unit acceleration)", f"{abs(qs_elastic) * MM:.2f} mm"],
        ["Q0, elastic hinge: one elastic mode on the hinge (rigid swing + first clamped mode, damper)",
         f"{mode['peak_q0'] * MM:.2f} mm at {mode['peak_time']:.3f} s"],
        ["Q0, elastic hinge: simulated (nonlinear shells, flexible center mirror)", f"{q0_el * MM:.2f} mm at {t_el:.3f} s"],
        ["servo: peak hinge acceleration of the law; quasi-static Q0", f"{a_servo:.3f} rad/s^2; {abs(qs_servo) * UM:.1f} um"],
        ["Q0, servo: simulated", f"{q0_sv * UM:.1f} um at {t_sv:.2f} s"],
        ["what gives the paper's Q0 = 0.05 mm: a quasi-static hinge acceleration of (time to reach 180 deg/s at it)",
         f"{alpha_paper:.3f} rad/s^2 ({math.radians(180.0) / alpha_paper:.1f} s)"],
        ["... or, on the elastic hinge, a petal of the same mass with first frequency (one-mode model)", f"{f_paper:.0f} Hz"],
        ["what gives the paper's 180 deg/s peak rate (rigid petal): a spring preload beyond the deployed angle (`elastic.free_angle_offset`)",
         f"{math.degrees(pre):.1f} deg" if math.isfinite(pre) else "none below 180 deg"],
        ["... or the damping (free angle at the deployed angle)",
         f"{c180 * 1e3 / DEG:.2f} N mm s/deg ({c180:.4f} N m s/rad)" if math.isfinite(c180) else "none"],
    ]
    text = (f"The elastic hinge's start torque ({torque0:.2f} N m) accelerates the petal at up to "
            f"{rigid.peak_accel:.0f} rad/s^2, but only for about J / c = {tau_damper * 1e3:.0f} ms: then the "
            f"damper carries the spring's torque and the petal swings at a nearly steady rate. Against the "
            f"petal's first period on its bracket ({1e3 / p.frequency:.0f} ms) that start is an impulse, not a "
            f"slowly applied load, so the quasi-static estimate ({abs(qs_elastic) * MM:.1f} mm) overstates Q0 and the "
            f"one-mode model ({mode['peak_q0'] * MM:.1f} mm) is the estimate to hold the simulation "
            f"({q0_el * MM:.2f} mm) against; what it leaves out is the center mirror's compliance at the hinge "
            f"and the petal's higher and nonlinear response. The servo's law is slow against that period: "
            f"its quasi-static estimate is {abs(qs_servo) * UM:.1f} um, the simulated peak {q0_sv * UM:.1f} um "
            f"({100 * (q0_sv / abs(qs_servo) - 1):+.0f}%). The paper's Q0 of 0.05 mm is a quasi-static response to {alpha_paper:.2f} rad/s^2, which "
            f"would take {math.radians(180.0) / alpha_paper:.0f} s to reach the paper's 180 deg/s; or, with the "
            f"hinge's sharp start, a petal about {f_paper / p.frequency:.0f} times stiffer in frequency. Neither "
            f"is the paper's 2 mm laminate petal.")
    return {"rows": rows, "values": v, "text": text}


def compare(runs, est) -> list[Statement]:
    """One :class:`Statement` per entry of :data:`STATEMENTS` from the report's runs and the
    estimates of :func:`estimates_table`."""
    v = est["values"]
    el, sv = runs["elastic-hinge"], runs["servo"]
    out = {}
    rate, t_rate = peak_time(el, "opening_rate", petal="A1")
    pre, c180 = v["preload_for_180"], v["damping_for_180"]
    out["elastic-rate-peak"] = (
        f"{rate * DEG:.1f} deg/s at {t_rate:.3f} s",
        f"{rate * DEG / 180.0:.2f} of the paper's: with K = 30 N mm/deg and c = 25 N mm s/deg the petal's "
        f"swing is overdamped (damping ratio {v['damping_ratio']:.1f}); the rigid petal peaks at "
        f"{v['rigid_peak_rate'] * DEG:.1f} deg/s; 180 deg/s needs a preload of {math.degrees(pre):.0f} deg "
        f"beyond the deployed angle or c = {c180 * 1e3 / DEG:.1f} N mm s/deg (estimates below).")
    ts = _settle_time(el)
    t_end = float(el["time"].values[-1])
    out["elastic-rate-zero"] = (
        f"below 1 deg/s from {ts:.2f} s" if math.isfinite(ts) else f"still above 1 deg/s at {t_end:g} s",
        (f"{ts - 4.0:+.2f} s from the paper's 4 s." if math.isfinite(ts) else
         f"the run ends at {t_end:g} s, before the rate settles."))
    srate, t_srate = peak_time(sv, "opening_rate", petal="A1")
    sc_T = float(sv["time"].values[-1])
    out["servo-law"] = (
        f"peak {srate * DEG:.1f} deg/s at {t_srate:.2f} s (cycloidal law, 85 deg in 85/15 = 5.67 s)",
        f"the paper's 15 deg/s is read as the mean rate (85 deg over 5.67 s); a cycloidal law's peak is "
        f"twice its mean ({srate * DEG / 15.0:.2f} x 15 deg/s); the run is {sc_T:g} s long.")
    q0, _ = peak_time(el, "q0_deformation", petal="A1")
    out["q0-elastic"] = (
        f"{q0 * MM:.3f} mm", f"{q0 / 0.05e-3:.0f} times the paper's; the one-mode estimate of the hinge's "
        f"start gives {v['one_mode_q0_elastic'] * MM:.1f} mm (see the estimates below for what the paper's value implies).")
    j, _ = peak_time(el, "jq0_deformation", petal="A1")
    out["jq0-elastic"] = (f"{j * MM:.3f} mm", f"{j / 0.4e-3:.1f} times the paper's.")
    js, _ = peak_time(sv, "jq0_deformation", petal="A1")
    out["jq0-servo"] = (
        f"{js * MM:.4f} mm", f"{js / 1e-6:.1f} times the paper's; the servo's loads are those of its law on "
        f"this petal (the petal's Q0: {v['simulated_q0_servo'] * UM:.1f} um simulated, "
        f"{v['quasi_static_q0_servo'] * UM:.1f} um quasi-static estimate).")
    qs, _ = peak_time(sv, "q0_deformation", petal="A1")
    out["q0-drives"] = (f"servo {qs * UM:.1f} um, elastic hinge {q0 * MM:.2f} mm",
                        f"agree: the servo's is {q0 / qs:.0f} times smaller." if qs < 0.1 * q0 else
                        f"differ: the servo's is only {q0 / qs:.1f} times smaller.")
    m = {k.split("/")[1]: peak_time(ds, "q0_deformation", petal="A1")[0] for k, ds in runs.items() if k.startswith("fig10/")}
    shell = m.get("ancf-shell", math.nan)
    plate, hcm = m.get("ancf-plate", math.nan) / shell - 1, m.get("hcm", math.nan) / shell - 1

    def history_gap(key):
        """Largest |Q0(method) - Q0(shell)| over the run, relative to the shell's peak."""
        a, b = runs.get("fig10/ancf-shell"), runs.get(f"fig10/{key}")
        if a is None or b is None:
            return math.nan
        qa, qb = (np.asarray(ds["q0_deformation"].sel(petal="A1").values, float) for ds in (a, b))
        n = min(len(qa), len(qb))
        return float(np.nanmax(np.abs(qa[:n] - qb[:n])) / shell)
    out["methods"] = (
        ", ".join(f"{k} {x * MM:.3f} mm" for k, x in m.items()) + " (peak |Q0|)",
        ("agree" if abs(plate) > 0.05 else "differ") + f": the plate's peak is {100 * plate:+.0f}% off the "
        f"curved shell's and its history {100 * history_gap('ancf-plate'):.0f}% of that peak (without its "
        f"curvature the petal is softer and rings lower); the hybrid coordinate method's peak "
        f"{100 * hcm:+.1f}%, its history within {100 * history_gap('hcm'):.1f}% of the peak (linear modes: "
        f"no geometric stiffening, which a 9 mm deflection of a 0.33 m petal barely needs; where it "
        f"parts first is the root's membrane response, e.g. the surface RMS).")
    point = {k: peak_time(runs[k], "pointing_deviation")[0] for k in ("strategy-a1", "strategy-a1a5", "strategy-a1a3a5a7")}
    a1, sym = point["strategy-a1"], max(point["strategy-a1a5"], point["strategy-a1a3a5a7"])
    out["pointing-order"] = (
        "A1 {:.3g} deg, A1+A5 {:.2g} deg, four {:.2g} deg (peaks)".format(*(x * DEG for x in point.values())),
        (("agree: the symmetric strategies' pointing stays zero to round-off" if sym < 1e-9 * a1 else
          f"agree: the symmetric strategies' peaks are {sym / a1:.2g} of A1 alone's")
         + " (the symmetric petals' reaction torques cancel)." if sym < 0.1 * a1 else
         f"differ: the symmetric strategies reach {sym / a1:.2f} of A1 alone's."))
    z = {k: (peak_time(runs[k], "mirror_center_displacement", xyz="z")[0], peak_time(runs[k], "satellite_displacement", xyz="z")[0])
         for k in ("strategy-a1", "strategy-a1a5", "strategy-a1a3a5a7")}
    zm = [x[0] for x in z.values()]
    zs = [x[1] for x in z.values()]
    grows = all(np.diff(zm) > 0) and all(np.diff(zs) > 0)
    out["z-order"] = (
        "mirror center {:.3f} / {:.3f} / {:.3f} mm, satellite {:.3f} / {:.3f} / {:.3f} mm (peak |z|, 1 / 2 / 4 petals)".format(
            *(x * MM for x in zm + zs)),
        (f"agree: {zm[2] / zm[0]:.1f} times from one petal to four (the centre of mass stays: the forward-folded "
         f"petals' mass moves back, along -z, as they unfold, and the rest of the spacecraft forward)." if grows else "differ: not monotonic in the number of petals."))
    return [Statement(key, q, paper, *out[key]) for key, q, paper in STATEMENTS]
