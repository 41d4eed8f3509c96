"""`petalsim paper`: the report pipeline end to end (quick form), the report in a real browser,
and the hand estimates against closed-form solutions."""
from __future__ import annotations

import json
import math
import re
import shutil
import subprocess

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from petalsim.cli import main
from petalsim.fdst import estimates as E
from petalsim.fdst.scenario import Scenario
from petalsim.report import paper
from petalsim.report.figures import FIGURES
from petalsim.report.paper import RUNS
from petalsim.report.statements import STATEMENTS

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "report"
    return out, paper(out, quick=True)


def _dom(path, tmp_path) -> str:
    """The page's DOM after load in headless Chromium (the flags Debian's build needs on a closed
    network, a fresh profile)."""
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=10000", "--dump-dom",
           path.resolve().as_uri()]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=True).stdout


def test_quick_report_writes_every_figure_and_statement(report):
    out, res = report
    assert res["failed"] == []
    assert sorted(res["runs"]) == sorted(r.key for r in RUNS)
    for num, _, _ in FIGURES:
        assert (out / "figures" / f"fig{num}.png").stat().st_size > 5000
    assert [n for n, _, _ in FIGURES] == list(range(10, 24))
    md = (out / "report.md").read_text()
    for key, quantity, paper_says in STATEMENTS:
        assert quantity in md and paper_says in md
    data = json.loads((out / "paper.json").read_text())
    assert len(data["statements"]) == len(STATEMENTS)
    assert all(r["status"] == "completed" for r in data["runs"])
    assert (out / "runs" / "servo" / "results.nc").exists()


def test_quick_report_numbers_follow_from_the_runs(report):
    _, res = report
    data = json.loads((res["json"]).read_text())
    st = {s["key"]: s for s in data["statements"]}
    q0 = float(np.abs(res["runs"]["elastic-hinge"]["q0_deformation"].sel(petal="A1")).max())
    assert f"{q0 * 1e3:.3f} mm" == st["q0-elastic"]["petalsim"]
    assert data["estimates"]["simulated_q0_elastic"] == pytest.approx(q0, rel=1e-12)


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed (.ci/run installs it)")
def test_report_renders_in_headless_chromium(report, tmp_path):
    out, res = report
    dom = _dom(res["html"], tmp_path)
    assert re.search(r'data-figures-loaded="(\d+)/(\d+)"', dom).groups() == (str(len(FIGURES)),) * 2
    table = re.search(r'<table id="statements">(.*?)</table>', dom, re.S).group(1)
    assert len(re.findall(r"<tr>", table.split("<tbody>")[1])) == len(STATEMENTS)
    # the check can fail: a page with one figure's data broken counts one figure fewer
    page = res["html"].read_text()
    broken = tmp_path / "broken.html"
    broken.write_text(page.replace("data:image/png;base64,iVBOR", "data:image/png;base64,AAAA", 1))
    got = re.search(r'data-figures-loaded="(\d+)/(\d+)"', _dom(broken, tmp_path)).groups()
    assert got == (str(len(FIGURES) - 1), str(len(FIGURES)))


def test_rerun_reuses_completed_runs(report, capsys):
    out, _ = report
    res = paper(out, quick=True, progress=True)
    assert res["failed"] == []
    assert capsys.readouterr().out.count("reused the completed run") == len(RUNS)


def test_cli_paper_refuses_a_foreign_folder(tmp_path, capsys):
    (tmp_path / "x.txt").write_text("not a report")
    assert main(["paper", "--out", str(tmp_path), "--quick"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "--force" in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.txt"]


# ---------------------------------------------------------------------- the hand estimates
def test_rigid_hinge_matches_the_closed_form_overdamped_swing():
    """J th'' + c th' + K th = K th_f from rest (no release ramp): th = th_f (1 + (s2 e^{s1 t} -
    s1 e^{s2 t}) / (s1 - s2)), rate = th_f s1 s2 (e^{s1 t} - e^{s2 t}) / (s1 - s2)."""
    sc = Scenario().updated({"elastic": {"release_time": 0.0}})
    p = E.petal_on_bracket(sc)
    K, c, J, thf = sc.elastic.stiffness, sc.elastic.damping, p.inertia, sc.petals.A1.fold_angle
    disc = math.sqrt(c * c - 4 * J * K)
    s1, s2 = (-c + disc) / (2 * J), (-c - disc) / (2 * J)
    t_peak = math.log(s2 / s1) / (s1 - s2)
    peak = thf * s1 * s2 * (math.exp(s1 * t_peak) - math.exp(s2 * t_peak)) / (s1 - s2)
    r = E.rigid_hinge(sc, p, t_end=1.0)
    assert r.peak_rate == pytest.approx(peak, rel=1e-4)       # sampled at <= 1 ms steps
    assert r.peak_time == pytest.approx(t_peak, abs=1e-3)
    assert r.peak_accel == pytest.approx(K * thf / J, rel=1e-6)


def test_petal_inertia_and_quasi_static_load_are_consistent():
    """The petal's mass and inertia about its hinge against the values of docs/model.md (computed
    there from the geometry); the first clamped mode carries almost all of the rotary inertia, and
    one mode gives the full static Q0 per unit hinge acceleration."""
    sc = Scenario()
    p = E.petal_on_bracket(sc)
    assert p.mass == pytest.approx(0.2926, rel=2e-3)                   # docs/model.md
    assert p.inertia == pytest.approx(0.01335, rel=1e-2)
    # the first mode holds almost all the rotary inertia, and one mode reproduces the static Q0
    assert p.participation ** 2 / p.inertia == pytest.approx(1.0, abs=0.02)
    one_mode = -p.participation * p.phi_q0 / p.omega1 ** 2
    assert one_mode == pytest.approx(p.q0_per_alpha, rel=2e-3)


def test_one_mode_model_against_a_reference_integrator():
    """The matrix-exponential stepping of the one-mode model against SciPy's Radau at tight
    tolerance (the same equations), and its quasi-static limit: a slow release gives Q0 ->
    q0_per_alpha x the rigid acceleration."""
    sc = Scenario()
    p = E.petal_on_bracket(sc)
    m = E.hinge_with_mode(sc, p, t_end=0.1)
    J, L, w1, e = p.inertia, p.participation, p.omega1, sc.elastic
    Minv = np.linalg.inv([[J, L], [L, 1.0]])
    th0 = sc.petals.A1.fold_angle

    def f(t, y):
        r = E.release_ramp(t, e.release_time)
        a = Minv @ [r * e.stiffness * (th0 - y[0]) - e.damping * y[2], -w1 * w1 * y[1]]
        return [y[2], y[3], a[0], a[1]]
    ref = solve_ivp(f, (0, 0.1), [0, 0, 0, 0], method="Radau", rtol=1e-10, atol=1e-14, dense_output=True,
                    max_step=1e-4)
    q_ref = p.phi_q0 * ref.sol(m["time"])[1]
    assert np.max(np.abs(m["q0"] - q_ref)) < 1e-4 * np.max(np.abs(q_ref))
    slow = Scenario().updated({"elastic": {"release_time": 1000.0}})          # [ms]: a 1 s ramp
    ms = E.hinge_with_mode(slow, E.petal_on_bracket(slow), t_end=0.6)
    i = int(np.searchsorted(ms["time"], 0.5))
    alpha = np.gradient(ms["rate"], ms["time"])[i]                         # the hinge's acceleration
    assert ms["q0"][i] == pytest.approx(p.q0_per_alpha * alpha, rel=0.02)


def test_servo_peak_acceleration_is_the_cycloids():
    sc = Scenario()
    T, th = sc.servo.duration, sc.petals.A1.fold_angle
    assert E.servo_peak_accel(sc) == pytest.approx(2 * math.pi * th / T ** 2, rel=1e-5)
