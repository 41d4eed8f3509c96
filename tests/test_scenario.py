"""Tests of petalsim.fdst.scenario (schema, units, validation, TOML round trip) and fdst.presets.

The defaults are checked against docs/model.md (the paper's values and the
documented assumptions).
"""
from __future__ import annotations

import dataclasses
import math
import tomllib

import pytest

from petalsim import units
from petalsim.errors import InputError
from petalsim.fdst.presets import PRESETS, get_preset
from petalsim.schema import schema_fields
from petalsim.fdst.scenario import (PETALS, MeshSpec, Scenario, format_schema, load_scenario,
                                    servo_motion)

DEG = math.pi / 180.0


# ---- defaults are the model of docs/model.md (SI inside) ----------------------------------
def test_defaults_are_the_fdst_model_in_si():
    s = Scenario()
    g, m, lam = s.geometry, s.mass, s.laminate
    assert (g.aperture_radius, g.focal_length, g.shaft_length, g.satellite_edge) == (0.5, 1.0, 0.4, 0.1)
    assert g.center_circumdiameter == pytest.approx(0.35, rel=1e-15)
    assert (m.satellite, m.shaft) == (1.33, 0.05)
    assert lam.material == "T300/5208" and lam.ply_material().density == 1650.0
    assert lam.ply_thickness == pytest.approx(0.125e-3, rel=1e-15) and lam.n_plies == 16
    assert lam.thickness == pytest.approx(2.0e-3, rel=1e-14)
    assert lam.angles == (90 * DEG,) * 16 and lam.center_reference_angle == 0.0
    assert s.elastic.stiffness == pytest.approx(1.7189, abs=1e-4)      # 30 N mm/deg
    assert s.elastic.damping == pytest.approx(1.4324, abs=1e-4)        # 25 N mm s/deg
    assert s.elastic.latch and s.elastic.free_angle_offset == 0.0
    assert s.servo.law == "cycloidal" and s.servo.duration == pytest.approx(85 / 15)
    assert s.servo.rate == pytest.approx(15 * DEG)
    assert (s.simulation.t_end, s.simulation.rho_inf) == (10.0, 0.8)
    assert s.support == "center-fixed" and s.deploying == ()
    for k, name in enumerate(PETALS):
        p = s.petals[name]
        assert p.fold == ("forward" if k % 2 == 0 else "backward")
        assert p.fold_angle == pytest.approx(85 * DEG) and p.drive == "hold"


def test_petal_defaults_survive_partial_tables():
    s = Scenario.from_dict({"petals": {"A2": {"drive": "servo"}, "A3": {"start_time": 2}}})
    assert s.petals.A2.fold == "backward" and s.petals.A2.drive == "servo"
    assert s.petals.A3.fold == "forward" and s.petals.A3.start_time == 2.0
    assert s.deploying == ("A2",)


# ---- quantities with units ---------------------------------------------------------------
@pytest.mark.parametrize("value", [500, 500.0, "500 mm", "0.5 m", "50 cm", "0.5m", "5e2 mm"])
def test_length_in_any_unit(value):
    assert Scenario.from_dict({"geometry": {"aperture_radius": value}}).geometry.aperture_radius == \
        pytest.approx(0.5, rel=1e-15)


def test_angle_and_compound_units():
    s = Scenario.from_dict({"petals": {"A1": {"fold_angle": "1.48 rad"}, "A2": {"fold_angle": "85 deg"}},
                            "elastic": {"stiffness": "1.7188733853924696 N m/rad",
                                        "damping": "25 N mm s/deg"},
                            "laminate": {"ply_thickness": "125 um"},
                            "servo": {"rate": "0.25 rad/s"}})
    assert s.petals.A1.fold_angle == 1.48
    assert s.petals.A2.fold_angle == pytest.approx(85 * DEG)
    assert s.elastic.stiffness == pytest.approx(units.nmm_per_deg_to_nm_per_rad(30), rel=1e-15)
    assert s.elastic.damping == pytest.approx(units.nmms_per_deg_to_nms_per_rad(25), rel=1e-15)
    assert s.laminate.ply_thickness == pytest.approx(1.25e-4)
    assert s.servo.rate == 0.25


def test_units_to_si_and_back_are_exact():
    for unit in ("mm", "deg", "N mm/deg", "N mm s/deg", "GPa", "deg/s", "kg/m^3", "s"):
        for x in (0.1, 1.0, 3.7, 85.0, 181.0, 1e-4, 123.456789):
            si = units.to_si(x, unit)
            assert units.to_si(units.from_si(si, unit), unit) == si
    assert units.parse_unit("N mm/deg")[1] == units.parse_unit("N m/rad")[1] == (2, 1, -2, -1)


# ---- validation: one line, field path, value, what is allowed --------------------------
BAD = [
    # (overrides, substrings the message must contain)
    ({"geometry": {"aperture_radius": "500 kg"}}, ["geometry.aperture_radius", "'500 kg'", "mass", "length"]),
    ({"geometry": {"aperture_radius": "wide"}}, ["geometry.aperture_radius", "'wide'", "mm"]),
    ({"geometry": {"aperture_radius": "500"}}, ["geometry.aperture_radius", "no unit"]),
    ({"geometry": {"aperture_radius": "500 furlong"}}, ["geometry.aperture_radius", "furlong"]),
    ({"geometry": {"aperture_radius": True}}, ["geometry.aperture_radius", "True"]),
    ({"petals": {"A1": {"fold_angle": "85 mm"}}}, ["petals.A1.fold_angle", "length", "angle"]),
    ({"petals": {"A1": {"fold_angle": 190}}}, ["petals.A1.fold_angle", "(0, 180) deg", "190"]),
    ({"laminate": {"ply_thickness": -0.125}}, ["laminate.ply_thickness", "> 0 mm", "-0.125"]),
    ({"laminate": {"n_plies": 16.5}}, ["laminate.n_plies", "integer", "16.5"]),
    ({"laminate": {"n_plies": 0}}, ["laminate.n_plies", ">= 1", "0"]),
    ({"laminate": {"ply_angles": [0, 90, 0]}}, ["laminate.ply_angles", "16", "3 values"]),
    ({"laminate": {"material": "steel"}}, ["laminate.material", "'steel'", "T300/5208", "custom"]),
    ({"laminate": {"material": "custom"}}, ["laminate.custom", "required"]),
    ({"laminate": {"material": "custom", "custom": {"E1": 181, "E2": 10.3, "G12": 7.17, "G13": 7.17,
                                                    "G23": 3.78, "density": 1650}}},
     ["laminate.custom.nu12", "missing required field"]),
    ({"laminate": {"material": "custom", "custom": {"E1": 181, "E2": 10.3, "G12": 7.17, "G13": 7.17,
                                                    "G23": 3.78, "nu12": 9, "density": 1650}}},
     ["laminate.custom.nu12", "sqrt(E1/E2)", "9"]),
    ({"laminate": {"custom": {"E1": 1, "E2": 1, "G12": 1, "G13": 1, "G23": 1, "nu12": 0.3,
                              "density": 1}}}, ["laminate.custom", "material = 'custom'"]),
    ({"geometry": {"center_circumdiameter": 1200}}, ["geometry.center_circumdiameter", "1200 mm", "1000 mm"]),
    ({"geometry": {"center_circumdiameter": "1.2 m"}}, ["geometry.center_circumdiameter", "1200 mm"]),
    ({"petals": {"A9": {"drive": "servo"}}}, ["petals.A9", "A1..A8"]),
    ({"petals": {"a1": {"drive": "servo"}}}, ["petals.a1", "A1..A8"]),
    ({"petals": {"A1": {"drive": "spring"}}}, ["petals.A1.drive", "'spring'", "'elastic', 'servo', 'hold'"]),
    ({"petals": {"A1": {"drive": 1}}}, ["petals.A1.drive", "string"]),
    ({"petals": {"A1": "servo"}}, ["petals.A1", "table", "'servo'"]),
    ({"petals": {"A1": {"speed": 3}}}, ["petals.A1.speed", "unknown key", "fold_angle"]),
    ({"geometry": {"apperture_radius": 500}}, ["geometry.apperture_radius", "unknown key", "aperture_radius"]),
    ({"colour": "red"}, ["colour", "unknown key"]),
    ({"support": "floating"}, ["support", "'floating'", "'free-floating'"]),
    ({"mesh": {"petal_n_circ": 6}}, ["geometry.hinge_fractions", "mesh.petal_n_circ = 1.5", "multiple of 4"]),
    ({"mesh": {"petal_n_circ": 5}}, ["mesh.petal_n_circ", "even", "5"]),
    ({"mesh": {"center_n": 3}}, ["mesh.center_n", "even", "3"]),
    ({"mesh": {"quadrature": "full"}}, ["mesh.quadrature", "integer", "'full'"]),
    ({"mesh": {"quadrature": 9}}, ["mesh.quadrature", "[3, 8]", "9"]),
    ({"mesh": {"quadrature": 2}}, ["mesh.quadrature", "[3, 8]", "2"]),
    ({"mesh": {"membrane": "mixed"}}, ["mesh.membrane", "'mixed'", "'assumed', 'compatible'"]),
    ({"mesh": {"membrane_stabilization": 0}}, ["mesh.membrane_stabilization", "(0, 1]"]),
    ({"mesh": {"petal_grading": 0.5}}, ["mesh.petal_grading", "[1, 20]", "0.5"]),
    ({"geometry": {"hub_radius": 200}}, ["geometry.hub_radius", "apothem", "200 mm"]),
    ({"servo": {"law": "table"}}, ["servo.table", "required", "law = 'table'"]),
    ({"servo": {"law": "sine"}}, ["servo.law", "'sine'", "'cycloidal'"]),
    ({"servo": {"law": "table", "table": [[0, 85], [2, 40], [1, 0]]}}, ["servo.table[2]", "increasing", "1 s"]),
    ({"servo": {"law": "table", "table": [[0, 85, 1], [1, 0]]}}, ["servo.table[0]", "[s, deg]"]),
    ({"servo": {"law": "table", "table": [[0, 60], [1, 0]]}, "petals": {"A1": {"drive": "servo"}}},
     ["servo.table", "60 deg", "petals.A1.fold_angle = 85 deg"]),
    ({"simulation": {"dt": 0}}, ["simulation.dt", "> 0 s"]),
    ({"simulation": {"dt": 20}}, ["simulation.dt", "simulation.t_end = 10 s", "20 s"]),
    ({"simulation": {"rho_inf": 1.2}}, ["simulation.rho_inf", "[0, 1]", "1.2"]),
    ({"output": {"every": 0}}, ["output.every", ">= 1"]),
    ({"output": {"plots": "yes"}}, ["output.plots", "true or false"]),
    ({"elastic": {"damping": "1 N m"}}, ["elastic.damping", "torque", "torsional damping"]),
    ({"mass": {"satellite": -1}}, ["mass.satellite", "> 0 kg", "-1"]),
    ({"geometry": []}, ["geometry", "table"]),
]


@pytest.mark.parametrize("overrides, needles", BAD, ids=[str(b[0])[:60] for b in BAD])
def test_bad_scenarios_name_the_field_value_and_rule(overrides, needles):
    with pytest.raises(InputError) as info:
        Scenario.from_dict(overrides)
    msg = str(info.value)
    assert "\n" not in msg
    for n in needles:
        assert n in msg, (n, msg)


def test_direct_construction_is_validated_too():
    s = Scenario()
    with pytest.raises(InputError, match=r"^mesh\.petal_n_circ: must be even"):
        dataclasses.replace(s, mesh=MeshSpec(petal_n_circ=7))


def test_invalid_toml_and_missing_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[geometry\naperture_radius = 1\n")
    with pytest.raises(InputError, match="bad.toml: invalid TOML"):
        load_scenario(p)
    with pytest.raises(InputError, match="no such scenario file"):
        load_scenario(tmp_path / "nope.toml")


# ---- round trip --------------------------------------------------------------------------
CUSTOM = {
    "name": "custom run", "description": "a \"quoted\" description, with unicode: θ",
    "support": "free-floating",
    "geometry": {"aperture_radius": "0.61 m", "focal_length": 1234.5, "center_circumdiameter": 333.3},
    "laminate": {"material": "custom", "n_plies": 8, "ply_angles": [0, 45, -45, 90, 90, -45, 45, 0],
                 "custom": {"E1": 1810, "E2": 103, "G12": 71.7, "G13": 71.7, "G23": 37.8,
                            "nu12": 0.28, "density": "1.65 g/cm^3"}},
    "mesh": {"center_n": 8, "petal_n_radial": 5, "petal_n_circ": 4, "quadrature": 3,
             "membrane": "compatible", "petal_grading": 1.7},
    "petals": {"A1": {"drive": "elastic", "fold_angle": 80.3}, "A5": {"drive": "servo", "start_time": 0.7},
               "A2": {"fold": "forward"}},
    "elastic": {"stiffness": 31.7, "free_angle_offset": 12.5, "latch": False},
    "servo": {"law": "table", "table": [[0, 85], ["1.5 s", "0.7 rad"], [3.3, 0]]},
    "simulation": {"t_end": 2.5, "dt": "0.7 ms", "rho_inf": 0.8},
    "output": {"every": 3, "vtu_every": 0, "plots": False},
}


@pytest.mark.parametrize("scenario", [Scenario(), Scenario.from_dict(CUSTOM)]
                         + [p.scenario() for p in PRESETS.values()], ids=lambda s: s.name)
def test_toml_round_trip(scenario, tmp_path):
    text = scenario.to_toml()
    tomllib.loads(text)                       # valid TOML
    path = scenario.save(tmp_path / "s.toml")
    back = load_scenario(path)
    assert back == scenario
    assert back.to_toml() == text


def test_round_trip_of_awkward_floats():
    s = Scenario.from_dict({"geometry": {"aperture_radius": 1000 * (0.1 + 0.2)},
                            "petals": {"A1": {"fold_angle": "1.2345678901234567 rad"}},
                            "simulation": {"dt": 1 / 3000}})
    assert Scenario.from_toml(s.to_toml()) == s


def test_updated_merges_and_validates():
    s = get_preset("servo").updated({"simulation": {"t_end": 2}})
    assert s.simulation.t_end == 2.0 and s.deploying == ("A1",)
    with pytest.raises(InputError, match="simulation.t_end"):
        s.updated({"simulation": {"t_end": -1}})


# ---- presets -----------------------------------------------------------------------------
def test_presets_validate_and_match_the_issue():
    assert set(PRESETS) >= {"default", "elastic-hinge", "servo", "strategy-a1", "strategy-a1a5",
                            "strategy-a1a3a5a7", "all-petals"}
    expect = {"elastic-hinge": (("A1",), "elastic", "center-fixed"),
              "servo": (("A1",), "servo", "center-fixed"),
              "strategy-a1": (("A1",), "servo", "free-floating"),
              "strategy-a1a5": (("A1", "A5"), "servo", "free-floating"),
              "strategy-a1a3a5a7": (("A1", "A3", "A5", "A7"), "servo", "free-floating"),
              "all-petals": (PETALS, "servo", "free-floating")}
    for name, p in PRESETS.items():
        s = p.scenario()
        assert s.name == name and p.description and "\n" not in p.description
        if name in expect:
            dep, drive, support = expect[name]
            assert s.deploying == dep and s.support == support
            assert {s.petals[n].drive for n in dep} == {drive}
            if name != "all-petals":
                assert s.simulation.t_end == 10.0
    d = get_preset("default")
    assert d.simulation.t_end <= 6.0 and d.deploying == ("A1",) and d.support == "center-fixed"
    with pytest.raises(InputError, match="no preset 'nope'"):
        get_preset("nope")


# ---- schema listing and drive laws -------------------------------------------------------
def test_schema_lists_every_field():
    rows = schema_fields(Scenario, collapse=False)
    paths = {r.path for r in rows}
    flat = {}

    def walk(d, prefix=""):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, prefix + k + ".")
            else:
                flat[prefix + k] = v
    walk(Scenario.from_dict(CUSTOM).to_dict())
    assert set(flat) <= paths
    assert {"laminate.custom.E1", "servo.table", "petals.A8.start_time"} <= paths
    text = format_schema()
    for r in schema_fields(Scenario):
        assert r.path in text and r.doc in text
    assert "petals.<A1..A8>.fold" in text and '"backward" (A2, A4, A6, A8)' in text
    assert "geometry.aperture_radius" in text and "500.0 mm" in text
    assert "| `geometry.aperture_radius` |" in format_schema(markdown=True)


def test_servo_laws():
    s = Scenario()
    th0 = 85 * DEG
    T = s.servo.duration
    assert servo_motion(s.servo, th0, 0.0) == (th0, 0.0, 0.0)
    th, rate, _ = servo_motion(s.servo, th0, T / 2)
    assert th == pytest.approx(th0 / 2) and rate == pytest.approx(-2 * th0 / T)
    assert servo_motion(s.servo, th0, T) == (0.0, 0.0, 0.0)
    assert abs(servo_motion(s.servo, th0, 1e-6)[1]) < 1e-9          # zero rate at the start
    c = s.updated({"servo": {"law": "constant-rate"}}).servo
    assert servo_motion(c, th0, 1.0)[:2] == pytest.approx((70 * DEG, -15 * DEG))
    tab = s.updated({"servo": {"law": "table", "table": [[0, 85], [2, 40], [4, 0]]}}).servo
    assert servo_motion(tab, th0, 2.0)[0] == pytest.approx(40 * DEG)
    assert servo_motion(tab, th0, 9.0) == (0.0, 0.0, 0.0)


def test_servo_breakpoints_reach_the_compiled_model():
    """The times where a servo law is not smooth (its start and end; a table's knots) and an
    elastic release's (the release and the end of its ramp) are the compiled model's breakpoints,
    shifted by each petal's start time: adaptive steps end there."""
    from petalsim.fdst.inputs import build_checked
    from petalsim.fdst.scenario import servo_breakpoints
    coarse = {"mesh": {"center_n": 4, "center_n_radial": 1, "center_grading": 1.0, "petal_n_radial": 1,
                       "petal_n_circ": 4, "petal_grading": 1.0, "quadrature": 3}}
    theta0 = math.radians(85.0)
    sc = get_preset("servo").updated({**coarse, "petals": {"A1": {"start_time": 0.5}}})
    assert servo_breakpoints(sc.servo, theta0) == (0.0, pytest.approx(85.0 / 15.0))
    bp = build_checked(sc).system.compile().breakpoints()
    assert bp.tolist() == pytest.approx([0.5, 0.5 + 85.0 / 15.0])
    rate = sc.updated({"servo": {"law": "constant-rate", "rate": 17.0}})
    assert servo_breakpoints(rate.servo, theta0) == (0.0, pytest.approx(85.0 / 17.0))
    table = sc.updated({"servo": {"law": "table", "table": [[0.0, 85.0], [2.0, 30.0], [4.0, 0.0]]}})
    assert servo_breakpoints(table.servo, theta0) == (0.0, 0.0, 2.0, 4.0)
    assert build_checked(table).system.compile().breakpoints().tolist() == pytest.approx([0.5, 2.5, 4.5])
    el = get_preset("elastic-hinge").updated(coarse)
    bp = build_checked(el).system.compile().breakpoints()
    assert bp.tolist() == pytest.approx([0.0, el.elastic.release_time])
