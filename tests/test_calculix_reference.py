"""The CalculiX reference model of the deployed mirror (benchmarks/calculix): its mesh, loads and
laminate cards, and (when ``ccx`` is installed) the bracket clamp and the level-1 results."""
from __future__ import annotations

import importlib
import json
import pathlib
import shutil
import sys

import numpy as np
import pytest

BENCH = pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "calculix"
sys.path.insert(0, str(BENCH))
ccx_mirror = importlib.import_module("ccx_mirror")
needs_ccx = pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX (ccx) not installed")


@pytest.fixture(scope="module")
def spec():
    return ccx_mirror.MirrorSpec.from_scenario()


@pytest.fixture(scope="module")
def level1(spec):
    lv = ccx_mirror.MeshLevel(1)
    return lv, ccx_mirror.build_parts(spec, lv)


def test_every_node_on_the_paraboloid(spec, level1):
    _, parts = level1
    _, xyz = ccx_mirror.node_table(parts)
    z = (xyz[:, 0] ** 2 + xyz[:, 1] ** 2) / (4 * spec.focal_length)
    assert np.abs(xyz[:, 2] - z).max() < 1e-15
    r = np.hypot(xyz[:, 0], xyz[:, 1])
    assert r.min() == pytest.approx(spec.hub_radius, rel=1e-12)
    assert r.max() == pytest.approx(spec.aperture_radius, rel=1e-12)


def test_load_points_and_hinge_nodes(spec, level1):
    lv, parts = level1
    where = dict(zip(*ccx_mirror.node_table(parts)))
    np.testing.assert_allclose(where[ccx_mirror.q0_node(parts, lv)], [0.5, 0.0, 0.0625], atol=1e-15)
    apothem = spec.circum_radius * np.cos(np.pi / 8)
    np.testing.assert_allclose(where[ccx_mirror.jq0_node(parts, lv)], [apothem, 0, apothem ** 2 / 4], atol=1e-15)
    for k in range(8):
        shared = ccx_mirror.hinge_nodes(parts, lv, k)
        assert len(shared) == 9                    # 4 elements between the hinge points at level 1
        ends = np.array([where[shared[0]], where[shared[-1]]])
        # the hinge points: fractions 0.25 and 0.75 of octagon edge k, both at one radius
        assert np.hypot(*ends[0, :2]) == pytest.approx(np.hypot(*ends[1, :2]), rel=1e-12)
        assert set(shared) <= set(parts[k + 1].elements.ravel().tolist())   # petal uses them
        assert set(shared) <= set(parts[0].elements.ravel().tolist())       # and the center


def test_levels_are_nested():
    t1 = ccx_mirror.edge_parameters(2, (0.25, 0.75))
    t2 = ccx_mirror.edge_parameters(4, (0.25, 0.75))
    np.testing.assert_array_equal(t2[::2], t1)
    assert {0.25, 0.5, 0.75} <= set(t1.tolist())
    steps = np.diff(t2)
    assert steps[3] < steps[2] and steps[4] < steps[5]      # graded toward the hinge point 0.25


def test_patch_load_is_one_newton_at_the_disk_centroid(spec, level1):
    lv, parts = level1
    where = dict(zip(*ccx_mirror.node_table(parts)))
    forces = ccx_mirror.patch_forces(parts[1], where[ccx_mirror.q0_node(parts, lv)])
    assert sum(forces.values()) == pytest.approx(1.0, abs=1e-12)
    centroid = sum(f * where[n] for n, f in forces.items())
    # half a 5 mm disk (3D distance) inside the rim, on the slope 1/4 there: in plan half an
    # ellipse, its centroid 4 R cos(atan 1/4) / (3 pi) inward (rim sag 0.025 mm, cells ~1 mm)
    R = ccx_mirror.PATCH_RADIUS
    assert centroid[0] == pytest.approx(0.5 - 4 * R * np.cos(np.arctan(0.25)) / (3 * np.pi), abs=2e-5)
    assert abs(centroid[1]) < 1e-9


def test_fibres_in_the_tangent_plane(spec, level1):
    _, parts = level1
    fibre, side = ccx_mirror.fibre_frames(spec, parts[1], np.pi / 2)     # petal A1: hoop fibres
    centres = parts[1].xyz[1::2, 1::2].reshape(-1, 3)
    normal = spec.normal(centres)
    hoop = np.column_stack([-centres[:, 1], centres[:, 0], np.zeros(len(centres))])
    hoop /= np.linalg.norm(hoop, axis=1, keepdims=True)
    np.testing.assert_allclose(fibre, hoop, atol=1e-14)
    assert np.abs((side * normal).sum(axis=1)).max() < 1e-14
    fibre, _ = ccx_mirror.fibre_frames(spec, parts[0], np.pi / 2)       # center: 90 deg from x
    centres = parts[0].xyz[1::2, 1::2].reshape(-1, 3)
    assert np.abs(fibre[:, 0]).max() < 1e-14
    assert np.abs((fibre * spec.normal(centres)).sum(axis=1)).max() < 1e-14


def test_plies_of_one_angle_merge_into_one_layer(spec):
    assert ccx_mirror.layers(spec, merge=True) == [(pytest.approx(2e-3, rel=1e-12), np.pi / 2)]
    assert len(ccx_mirror.layers(spec, merge=False)) == 16
    cross = ccx_mirror.MirrorSpec(**{**spec.__dict__, "ply_angles": (0.0, np.pi / 2) * 8})
    assert len(ccx_mirror.layers(cross, merge=True)) == 16


@needs_ccx
def test_bracket_clamps_a_strip_like_beam_theory(tmp_path):
    strip = importlib.import_module("strip_check")
    beam = strip.beam_deflection(strip.LENGTH)
    assert strip.run_strip(tmp_path, "bracket") == pytest.approx(beam, rel=2e-5)
    assert strip.run_strip(tmp_path, "boundary") == pytest.approx(beam, rel=2e-5)
    # a rigid body of the shell nodes holds positions only: the strip hangs on a hinge
    assert abs(strip.run_strip(tmp_path, "rigid-nodes")) > 1e3 * beam


@needs_ccx
@pytest.mark.slow
def test_level1_reproduces_the_recorded_reference(spec, tmp_path):
    deployed = importlib.import_module("deployed_ccx")
    recorded = json.loads((BENCH.parent / "results" / "calculix_deployed.json").read_text())
    ref = recorded["cases"][0]["levels"][0]
    assert recorded["cases"][0]["shear_factor"] == 1.0 and ref["level"] == 1
    row = deployed.solve_level(tmp_path, spec, 1, "S8R", False, 8, "test")
    np.testing.assert_allclose(row["frequency_hz"], ref["frequency_hz"], rtol=1e-5)
    for q, w in ref["deflection_m_per_n"].items():
        assert row["deflection_m_per_n"][q] == pytest.approx(w, rel=1e-5)


def compliance(p: dict) -> np.ndarray:
    """Orthotropic 3D compliance (Voigt 11, 22, 33, 23, 13, 12) of engineering constants,
    ``nu_ij`` the contraction along j under a stress along i (CalculiX's convention)."""
    E = np.array([p["E1"], p["E2"], p["E3"]])
    nu = {(0, 1): p["nu12"], (0, 2): p["nu13"], (1, 2): p["nu23"]}
    S = np.zeros((6, 6))
    S[range(3), range(3)] = 1.0 / E
    for (i, j), v in nu.items():
        S[i, j] = S[j, i] = -v / E[i]
    S[3, 3], S[4, 4], S[5, 5] = 1.0 / p["G23"], 1.0 / p["G13"], 1.0 / p["G12"]
    return S


def test_turned_ply_is_the_ply_turned_90_degrees(spec):
    S = compliance(spec.ply)
    swap = [1, 0, 2, 4, 3, 5]              # axes 1 <-> 2: 23 <-> 13, 12 stays
    np.testing.assert_allclose(compliance(ccx_mirror.turned_ply(spec.ply)), S[np.ix_(swap, swap)], rtol=1e-12)


def test_global_frames_deck(spec):
    deck, parts, _ = ccx_mirror.mirror_deck(spec, ccx_mirror.MeshLevel(1), frames="global", merge_plies=True)
    assert deck.count("*SHELL SECTION") == 9 and "SYSTEM=CYLINDRICAL" in deck
    assert deck.count(",, PLY90, CYLINDER") == 8                         # merged plies: one layer
