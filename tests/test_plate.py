"""The paper's ANCF plate (a petal as a flat stress-free plate in the plane of its hinge line):
the flat limit of the curved shell, its own mesh convergence, and the method comparison."""
from __future__ import annotations

import numpy as np
import pytest

import petalsim as ps
from petalsim.fdst.methods import compare, plot_q0_by_method
from petalsim.fdst.model import build_geometry, build_laminate
from petalsim.shell_model import ShellModel
from petalsim.fdst.convergence import refined_mesh_spec


def q0_deflection(sc, method, level=1):
    """A1 clamped on its hinge-bracket nodes, 1 N along z at Q0: the deflection [m]."""
    sc = sc.updated({"mesh": refined_mesh_spec(sc, level), "petals": {"A1": {"method": method}}})
    geo = build_geometry(sc)
    mesh = geo.petal_mesh(0)
    _, nodes = geo.hinge_edge_nodes(0)
    model = ShellModel(mesh, build_laminate(sc))
    model.clamp(nodes)
    q0 = mesh.node_sets["rim_mid"]
    model.add_force(q0, (0.0, 0.0, 1.0))
    return model.displacement(model.solve_linear(), q0)[0, 2]


def test_plate_is_the_flat_limit_of_the_shell():
    """On a paraboloid with f = 1e4 m the curved shell's Q0 deflection is the plate's (1%)."""
    sc = ps.get_preset("method-comparison").updated({"geometry": {"focal_length": "1e4 m"}})
    assert q0_deflection(sc, "ancf-plate") == pytest.approx(q0_deflection(sc, "ancf-shell"), rel=0.01)


def test_plate_converges_and_is_softer_than_the_curved_shell():
    """Default mesh, 2x, 4x: the plate's Q0 deflection changes by < 5% from n to 2n (and
    monotonically); the curvature stiffens the real petal: its deflection is 30-50% smaller."""
    sc = ps.get_preset("method-comparison")
    w = [q0_deflection(sc, "ancf-plate", L) for L in (1, 2, 4)]
    assert abs(w[1] / w[0] - 1) < 0.05 and abs(w[2] / w[1] - 1) < 0.05
    assert abs(w[2] - w[1]) < abs(w[1] - w[0])
    shell = q0_deflection(sc, "ancf-shell")
    assert 0.5 < shell / w[0] < 0.7


def test_method_comparison_runs_every_method(tmp_path):
    sc = ps.get_preset("method-comparison").updated({
        "simulation": {"t_end": 0.04, "dt": 1e-3}, "output": {"every": 5, "vtu_every": 0, "plots": False},
        "mesh": {"center_n": 4, "center_n_radial": 3, "petal_n_radial": 3, "petal_n_circ": 4,
                 "center_grading": 1.3 ** 3, "petal_grading": 1.3 ** 3}})     # steps growing by 1.3
    runs = compare(sc, out=tmp_path)
    assert set(runs) == {"ancf-shell", "ancf-plate", "hcm"}
    q = {m: np.abs(ds["q0_deformation"].values[:, 0]).max() for m, ds in runs.items()}
    assert q["hcm"] == pytest.approx(q["ancf-shell"], rel=0.05)
    assert q["ancf-plate"] > 1.2 * q["ancf-shell"]           # the flat plate is softer
    assert (tmp_path / "q0_by_method.png").read_bytes()[:4] == b"\x89PNG"
    assert np.isnan(runs["ancf-plate"]["surface_rms_total"].values).all()
