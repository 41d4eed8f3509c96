"""Nested refinement of the telescope's meshes and the edges graded toward the hinge points.

A refined mesh must contain every node of the coarser one (the three nested meshes of a
Richardson estimate, Roache 1998 ch. 5), the gradings must describe the lines and not the counts,
and the hinge points must stay nodes of both sides of every hinge at every level.
"""
import numpy as np
import pytest

from petalsim.errors import InputError
from petalsim.fdst import mesh as FM
from petalsim.fdst.geometry import MirrorGeometry
from petalsim.fdst.model import build_geometry
from petalsim.fdst.presets import get_preset
from petalsim.fdst.refine import refine
from petalsim import mesh as M


@pytest.mark.parametrize("grading", [1.0, 4.0, 13.0])
@pytest.mark.parametrize("k", [2, 3, 4])
def test_graded_lines_nest_for_any_factor(grading, k):
    t = M.graded(5, grading)
    assert np.array_equal(M.graded(5 * k, grading)[::k], t)
    assert t[0] == 0.0 and t[-1] == 1.0 and np.all(np.diff(t) > 0)


def test_grading_is_the_ratio_of_the_end_steps_in_the_limit():
    for G in (2.0, 4.83, 10.0):
        h = np.diff(M.graded(400, G))
        assert h[-1] / h[0] == pytest.approx(G, rel=2e-2)
        # consecutive steps grow by G^(1/n)
        np.testing.assert_allclose(h[1:] / h[:-1], G ** (1 / 400), rtol=1e-9)


@pytest.mark.parametrize("n", [4, 8, 12, 16])
def test_hinge_edge_fractions_put_the_hinge_points_and_the_midpoint_on_nodes(n):
    t = FM.hinge_edge_fractions(n, (0.25, 0.75), 5.0)
    assert t[0] == 0.0 and t[-1] == 1.0 and np.all(np.diff(t) > 0)
    assert t[n // 4] == 0.25 and t[3 * n // 4] == 0.75 and t[n // 2] == pytest.approx(0.5, abs=1e-15)
    np.testing.assert_allclose(t[::-1], 1.0 - t, atol=1e-15)   # symmetric about the edge midpoint


def test_hinge_edge_steps_are_finest_at_the_hinge_points():
    n = 32
    t = FM.hinge_edge_fractions(n, (0.25, 0.75), 6.0)
    h = np.diff(t)
    j0 = n // 4
    # the two steps touching each hinge point are the smallest; steps grow away from it
    assert h[j0 - 1] == pytest.approx(h[j0], rel=1e-12)
    assert h[j0] == pytest.approx(h.min(), rel=1e-12)
    assert np.all(np.diff(h[j0:n // 2]) > 0) and np.all(np.diff(h[:j0]) < 0)
    # each quarter (8 steps) is graded by 6 from its hinge point: far step / near one = 6^(7/8)
    assert h[0] / h[j0 - 1] == pytest.approx(6.0 ** (7 / 8), rel=1e-12)
    assert h[n // 2 - 1] / h[j0] == pytest.approx(6.0 ** (7 / 8), rel=1e-12)


def test_hinge_edge_fractions_refuse_hinges_off_the_nodes():
    with pytest.raises(InputError, match="hinge_fractions"):
        FM.hinge_edge_fractions(6, (0.25, 0.75), 2.0)


@pytest.mark.parametrize("k", [2, 4])
def test_refined_telescope_mesh_contains_the_coarse_one(k):
    sc = get_preset("all-petals").updated({"mesh": {"hinge_grading": 4.0}})
    g1, gk = build_geometry(sc), build_geometry(refine(sc, k))
    c1, ck = g1.center_mesh.chart, gk.center_mesh.chart
    n1, nk = 8 * g1.n_center, 8 * gk.n_center
    ck_rings = ck.reshape(-1, nk, 2)[::k, ::k]                 # ring i, ray j of the coarse mesh
    assert np.array_equal(ck_rings, c1.reshape(-1, n1, 2))
    p1, pk = g1.petal_mesh(3).chart, gk.petal_mesh(3).chart
    r1, rk = g1.n_radial + 1, gk.n_radial + 1
    assert np.array_equal(pk.reshape(-1, rk, 2)[::k, ::k], p1.reshape(-1, r1, 2))
    for geo in (g1, gk):      # the hinge points: the same positions on both sides of each hinge
        for j in range(8):
            c, p = geo.hinge_nodes(j)
            np.testing.assert_allclose(geo.petal_mesh(j).nodes[p], geo.center_mesh.nodes[c], atol=1e-15)


def test_refine_multiplies_every_count_and_keeps_the_gradings():
    sc = get_preset("servo")
    r = refine(sc, 3).mesh
    m = sc.mesh
    assert (r.center_n, r.center_n_radial, r.petal_n_radial, r.petal_n_circ) == \
        (3 * m.center_n, 3 * m.center_n_radial, 3 * m.petal_n_radial, 3 * m.petal_n_circ)
    assert (r.center_grading, r.petal_grading, r.hinge_grading) == \
        (m.center_grading, m.petal_grading, m.hinge_grading)
    assert refine(sc, 1) is sc
    for bad in (0, 9, 1.5, True, "2"):
        with pytest.raises(InputError, match="refine"):
            refine(sc, bad)


def test_geometry_defaults_match_the_scenario_defaults():
    sc = get_preset("all-petals")
    g = build_geometry(sc)
    d = MirrorGeometry()
    assert (g.center_grading, g.petal_grading, g.hinge_grading) == (d.center_grading, d.petal_grading, d.hinge_grading)


def test_cli_refine_option_writes_the_refined_scenario(tmp_path, capsys):
    """`petalsim run --refine K`: the scenario's meshes refined K times (the same scenario as
    ``refine``); K out of range is one line naming the option, and nothing is written."""
    from petalsim.cli import main
    from petalsim.fdst.scenario import load_scenario
    path = tmp_path / "r2.toml"
    assert main(["run", "--preset", "servo", "--refine", "2", "--save-scenario", str(path)]) == 0
    assert load_scenario(path) == refine(get_preset("servo"), 2)
    bad = tmp_path / "bad.toml"
    assert main(["run", "--preset", "servo", "--refine", "0", "--save-scenario", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "petalsim: error: --refine 0: must be a whole number in 1..8, got 0" and not bad.exists()
