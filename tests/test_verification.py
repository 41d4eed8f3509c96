"""The element verification cases of ``petalsim verify``, asserted.

Each case compares against a published or closed-form reference (cited in
``petalsim/verify/references.py`` and in each case's docstring) with the tolerance the issue
sets: Navier 1%, Sze et al. (2004) cantilever and slit plate 2%, pinched cylinder 3%,
MacNeal-Harder hemisphere 10% on the 4 x 4 quarter and 2% from 8 x 8, patch tests and
rigid-body/orientation/tangent checks to round-off.
"""
import json

import pytest

from petalsim.cli import main
from petalsim.verify import cases

SLOW = {"sze_slit_annular_plate", "sze_pinched_cylinder"}


@pytest.mark.parametrize("case", [pytest.param(c, id=c.__name__, marks=[pytest.mark.slow] if c.__name__ in SLOW else [])
                                  for c in cases.CASES])
def test_case_matches_reference(case):
    checks = case()
    assert checks, "a case must check something"
    failed = [c.line() for c in checks if not c.passed]
    assert not failed, "\n".join(failed)


def test_hemisphere_mesh_convergence_is_monotone_and_converges():
    rows = cases.hemisphere_convergence(ns=(4, 8, 16))
    errors = [r[-1] for r in rows]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.01


def test_verify_cli_writes_json(tmp_path, monkeypatch):
    from petalsim.fdst import convergence
    monkeypatch.setattr(cases, "CASES", (cases.t300_reduced_stiffness, cases.rigid_body_motion))
    full_table = cases.hemisphere_convergence
    monkeypatch.setattr(cases, "hemisphere_convergence", lambda: full_table(ns=(4,)))
    petal = convergence.clamped_petal
    monkeypatch.setattr(convergence, "clamped_petal", lambda: petal(levels=(1, 2)))
    monkeypatch.setattr(convergence, "center_on_hub", lambda: [])
    out = tmp_path / "v.json"
    assert main(["verify", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    names = {c["quantity"] for c in data["checks"]}
    assert "Q11 [GPa]" in names and all(c["passed"] for c in data["checks"])
    for c in data["checks"]:
        assert {"computed", "reference", "rel_error", "passed"} <= set(c)
    assert data["hemisphere_convergence"][0]["n"] == 4
    rows = data["telescope_convergence"]
    assert rows[0]["study"] == "clamped petal" and rows[0]["quantity"] == "f1"
    assert len(rows[0]["values"]) == 2 and rows[0]["change_to_twice_finer"] < 0.02
