"""The linear solvers of the Newton iteration (``NewtonOptions.linear_solver``,
``simulation.linear_solver``): every option gives SuperLU's results to 1e-10, and PARDISO's
thread count does not change them beyond that.

PARDISO is the optional ``petalsim[pardiso]``; its tests are skipped where it is not installed.
"""
import numpy as np
import pytest
import scipy.sparse as sp

import petalsim as ps
from petalsim.mesh import rectangle
from petalsim.solvers import NewtonOptions, factor_check, linalg, mkl_library, newton, pardiso
from petalsim.solvers.generalized_alpha import GeneralizedAlpha, Integrator
from petalsim.solvers._residual_numba import relative_residual, symmetric_upper
from test_reproducible import COARSE, history
from waits import STARTUP

needs_pardiso = pytest.mark.skipif(not mkl_library.available(), reason="petalsim[pardiso] not installed")



def _hub_and_plate(hub_mass=10.0, hub_inertia=(0.5, 0.4, 0.3), torque=0.4, duration=0.2):
    """A free-floating hub and a 2 mm aluminium plate hinged to it, spun up by a joint torque
    pulse ``torque sin^2(pi t / duration)`` [N m]: shells, a rigid body, a revolute joint
    (saddle-point matrix with multipliers)."""
    mesh = rectangle(1.0, 0.5, 4, 2, origin=(0.2, -0.25))
    el = ps.KirchhoffShell(mesh, ps.Laminate.isotropic(70e9, 0.33, 2700.0, 2e-3))
    s = ps.System(gravity=None)
    hub = s.add_rigid_body(hub_mass, np.diag(hub_inertia), (0.0, 0.0, 0.0))
    plate = s.add_shell(el)
    j = s.add_revolute(hub, plate, points=mesh.nodes[mesh.node_sets["u0"]], axis=(0, 1, 0))
    s.add_joint_torque(j, lambda t: torque * np.sin(np.pi * t / duration) ** 2 if t < duration else 0.0)
    return s, plate, j


def _simulate(solver, **newton):
    s, plate, j = _hub_and_plate()
    out = s.simulate(0.3, 1e-3, rho_inf=0.9, output_every=5,
                     newton=NewtonOptions(linear_solver=solver, **newton))
    assert out.success, out.message
    return out.coordinates(plate), out.joint_angle(j)


@needs_pardiso
def test_pardiso_solves_the_saddle_point_matrix_like_superlu():
    """The iteration matrix of the hub and plate (shell stiffness and mass, rigid inertia,
    constraint rows): PARDISO's solution equals SuperLU's to 1e-10 of its norm; a refactorization
    with the same pattern (the symbolic analysis kept) solves like a fresh one (1e-12)."""
    s, _, _ = _hub_and_plate()
    p = s.compile()
    zero_n, zero_m = np.zeros(p.n), np.zeros(p.m)
    A = p.iteration_matrix(0.0, p.q0, p.v0, zero_n, zero_m, 1.0, 0.5, 1e-6, 1.0).tocsr()
    b = np.random.default_rng(3).standard_normal(A.shape[0])
    x_ref = linalg.Factorization(A).solve(b)
    fac = pardiso.PardisoFactorization(A)
    x = fac.solve(b)
    assert np.abs(x - x_ref).max() <= 1e-10 * np.abs(x_ref).max()
    assert fac.nnz > A.nnz / 2
    B = (A * 2.0).tocsr()
    x2 = fac.refactor(B).solve(b)
    assert np.abs(x2 - 0.5 * x_ref).max() <= 1e-10 * np.abs(x_ref).max()
    x3 = pardiso.PardisoFactorization(B).solve(b)
    assert np.abs(x2 - x3).max() <= 1e-12 * np.abs(x3).max()


@needs_pardiso
def test_pardiso_runs_match_superlu_to_1e10():
    """0.3 s of the hub and plate (the plate swings over 1 degree and bends): coordinates and joint
    angle histories by PARDISO and SuperLU agree to 1e-10 of their ranges (Newton tolerance
    1e-13, so that the solvers' round-off and not the tolerance is compared)."""
    qa, ta = _simulate("superlu", tol=1e-13, factorization_cost=30.0)
    qb, tb = _simulate("pardiso", tol=1e-13, factorization_cost=30.0)
    assert np.degrees(np.abs(ta).max()) > 1.0
    assert np.abs(qa - qb).max() <= 1e-10 * np.abs(qa).max()
    assert np.abs(ta - tb).max() <= 1e-10 * np.abs(ta).max()


@needs_pardiso
def test_telescope_by_pardiso_matches_superlu_and_one_thread():
    """The elastic-hinge telescope, coarse mesh, 30 ms: opening angle and deformations by
    PARDISO on all cores, PARDISO on one thread and SuperLU agree to 1e-10 of their peaks, the
    Newton tolerance 1e-12 so that the solvers and not the tolerance are compared (at the
    default 1e-10 two converged runs may differ by about the tolerance: 1.4e-10 was seen)."""
    sc = ps.get_preset("elastic-hinge").updated(COARSE)
    ref = history(sc, None, "superlu", tol=1e-12)
    peak = np.abs(ref).max(axis=0)
    assert peak[0] > 1e-3                                    # the petal moved
    for other in (history(sc, None, "pardiso", tol=1e-12), history(sc, 1, "pardiso", tol=1e-12)):
        # (columns that stay at round-off, the held petals' angles of ~4e-16 rad, are compared
        # to 1e-10 of 1e-4: 1e-14, where they differ by ~9e-16)
        assert np.all(np.abs(other - ref).max(axis=0) <= 1e-10 * np.maximum(peak, 1e-4))


def _saddle_point(n=200, m=30, seed=4):
    """A random symmetric saddle-point matrix ``[[S, J^T], [J, 0]]`` (``S`` positive definite,
    ``J`` of full row rank) with its whole diagonal stored, by rows."""
    rng = np.random.default_rng(seed)
    R = sp.random(n, n, density=0.03, random_state=seed)
    S = R @ R.T + sp.diags(1.0 + rng.random(n))
    J = sp.random(m, n, density=0.1, random_state=seed + 1) + sp.eye(m, n)
    A = sp.bmat([[S, J.T], [J, None]], format="coo")
    d = np.arange(n + m)                     # explicit zeros on the multipliers' diagonal
    return sp.csr_matrix((np.concatenate([A.data, np.zeros(n + m)]),
                          (np.concatenate([A.row, d]), np.concatenate([A.col, d]))), shape=A.shape)


@needs_pardiso
def test_pardiso_factorizes_a_symmetric_saddle_point_matrix_as_ldlt():
    """A symmetric saddle-point matrix (by rows or by columns) is factorized as ``L D L^T`` with
    fewer nonzeros than its ``L U`` (the telescope's: half), and solves like SuperLU to 1e-12; ``symmetric =
    "never"`` gives ``L U`` and the same solution."""
    A = _saddle_point()
    b = np.random.default_rng(5).standard_normal(A.shape[0])
    x_ref = linalg.Factorization(A.tocsc()).solve(b)
    lu = pardiso.PardisoFactorization(A, symmetric="never")
    assert not lu.symmetric
    for given in (A, A.tocsc()):
        ldl = pardiso.PardisoFactorization(given)
        assert ldl.symmetric
        assert ldl.nnz < 0.8 * lu.nnz
        for x in (ldl.solve(b), lu.solve(b)):
            assert np.abs(x - x_ref).max() <= 1e-12 * np.abs(x_ref).max()


@needs_pardiso
def test_pardiso_symmetry_is_decided_at_every_factorization():
    """The same pattern with an entry made 1e-9 asymmetric goes to ``L U`` (re-analysed), back
    to ``L D L^T`` only after three symmetric matrices in a row; round-off asymmetry (1e-15) stays
    ``L D L^T``; every factorization solves to 1e-12. A pattern without its diagonal stored, or
    not structurally symmetric, is ``L U``."""
    A = _saddle_point()
    b = np.random.default_rng(6).standard_normal(A.shape[0])
    coo = A.tocoo()
    k = int(np.flatnonzero((coo.row < coo.col) & (coo.row < 200) & (coo.col < 200))[0])
    pos = A.indptr[coo.row[k]] + np.flatnonzero(A.indices[A.indptr[coo.row[k]]:A.indptr[coo.row[k] + 1]] == coo.col[k])[0]

    def skewed(rel):
        B = A.copy()
        B.data[pos] *= 1.0 + rel
        return B
    fac = pardiso.PardisoFactorization(A)
    modes, analyses = [], []
    for B in (skewed(1e-15), skewed(1e-9), A, A, A, A):
        fac.refactor(B)
        modes.append(fac.symmetric)
        analyses.append(fac.refactorizations == 0)
        x = fac.solve(b)
        assert np.abs(B @ x - b).max() <= 1e-12 * np.abs(B).max() * np.abs(x).max()
    assert modes == [True, False, False, False, True, True]
    assert analyses == [False, True, False, False, True, False]
    no_diagonal = sp.bmat([[sp.eye(3) + sp.eye(3, k=1) + sp.eye(3, k=-1), None], [None, sp.eye(2)]], format="csr")
    no_diagonal = sp.csr_matrix(no_diagonal + sp.csr_matrix(([1.0, 1.0], ([3, 4], [4, 3])), shape=(5, 5)))
    no_diagonal.setdiag([2.0, 2.0, 2.0, 0.0, 0.0])
    no_diagonal.eliminate_zeros()
    assert not pardiso.PardisoFactorization(no_diagonal).symmetric
    one_sided = sp.csr_matrix(sp.eye(4) * 3.0 + sp.csr_matrix(([1.0], ([0], [3])), shape=(4, 4)))
    assert not pardiso.PardisoFactorization(one_sided).symmetric


@needs_pardiso
def test_a_small_skew_part_is_factorized_as_ldlt_of_the_symmetric_part():
    """A Newton matrix may be an approximation: with ``skew_tol`` (Newton matrices:
    ``NEWTON_SKEW_TOL``) a pair of entries that differ by 1e-3 of their rows' largest entries
    (what the elastic hinge's damper leaves in its bracket rows) gives the ``L D L^T`` of the
    symmetric part, solving that part to 1e-12 and the matrix itself to about the skew (a
    modified-Newton approximation); its check is against the part it factorizes. A pair 0.1
    apart, or ``skew_tol`` 0, gives ``L U`` of the matrix itself, exact to 1e-12."""
    A = _saddle_point()
    b = np.random.default_rng(8).standard_normal(A.shape[0])
    row_max = np.asarray(abs(A).max(axis=1).todense()).ravel()
    coo = A.tocoo()
    k = int(np.flatnonzero((coo.row < coo.col) & (coo.col < 200))[0])
    i, j = int(coo.row[k]), int(coo.col[k])
    pos = A.indptr[i] + int(np.flatnonzero(A.indices[A.indptr[i]:A.indptr[i + 1]] == j)[0])

    def skewed(eps):
        B = A.copy()
        B.data[pos] += eps * np.sqrt(row_max[i] * row_max[j])
        return B
    B = skewed(1e-3)
    sym = (0.5 * (B + B.T)).tocsr()
    x_sym = np.linalg.solve(sym.toarray(), b)
    x_B = np.linalg.solve(B.toarray(), b)
    fac = linalg.factorize(B, "pardiso", skew_tol=linalg.NEWTON_SKEW_TOL)
    assert isinstance(fac, pardiso.PardisoFactorization) and fac.symmetric
    x = fac.solve(b)
    assert np.abs(x - x_sym).max() <= 1e-12 * np.abs(x_sym).max()
    assert 1e-8 * np.abs(x_B).max() < np.abs(x - x_B).max() <= 1e-2 * np.abs(x_B).max()
    for exact in (linalg.factorize(B, "pardiso"),
                  linalg.factorize(skewed(0.1), "pardiso", skew_tol=linalg.NEWTON_SKEW_TOL)):
        assert not exact.symmetric
    x_far = np.linalg.solve(skewed(0.1).toarray(), b)
    assert np.abs(exact.solve(b) - x_far).max() <= 1e-12 * np.abs(x_far).max()
    assert np.abs(linalg.factorize(B, "pardiso").solve(b) - x_B).max() <= 1e-12 * np.abs(x_B).max()


@needs_pardiso
def test_elastic_hinge_newton_matrices_are_factorized_as_ldlt(monkeypatch):
    """The elastic hinge's Newton matrices are not symmetric to round-off (the damper's
    ``c g (H q')^T`` and the brackets' inertial tangent) but within ``NEWTON_SKEW_TOL``: every
    one of a coarse deployment's is factorized as ``L D L^T`` (the same run as by SuperLU to
    1e-10: test_telescope_by_pardiso_matches_superlu_and_one_thread)."""
    from petalsim.fdst.inputs import build_checked
    strict, ldlt = [], []

    def recording(A, *args, **kwargs):
        strict.append(_is_symmetric(A))
        fac = linalg.factorize(A, *args, **kwargs)
        ldlt.append(fac.symmetric)
        return fac
    monkeypatch.setattr(newton, "factorize", recording)
    p = build_checked(ps.get_preset("elastic-hinge").updated(COARSE)).system.compile()
    integ = Integrator(p, GeneralizedAlpha(0.8), NewtonOptions(linear_solver="pardiso", factorization_cost=1.0))
    assert integ.run(p.q0, p.v0, 0.1, 2e-3, 10).status.success
    assert len(ldlt) >= 4 and all(ldlt)
    assert not all(strict)                    # (skew parts the strict test sees)


@needs_pardiso
def test_failed_factors_of_the_symmetric_part_are_retried_with_the_matrix_itself(monkeypatch):
    """Two rigid bodies on a hinge spinning at 36 rad/s, no gravity, dt = 20 ms: their gyroscopic
    Newton matrices are far from symmetric. With every Newton matrix taken as its symmetric part
    (the tolerance made huge) Newton fails in places; the failed attempt is retried with the
    matrix itself before the step is cut, and the run converges: linear momentum and the centre
    of mass exact, the constraints to 1e-10."""
    monkeypatch.setattr(newton, "NEWTON_SKEW_TOL", 1e6)
    s = ps.System(gravity=(0.0, 0.0, 0.0))
    w = (30.0, 20.0, 5.0)
    a = s.add_rigid_body(2.0, np.diag([0.1, 0.2, 0.3]), (0.0, 0.0, 0.0), angular_velocity=w)
    b = s.add_rigid_body(1.0, np.diag([0.05, 0.02, 0.04]), (0.3, 0.0, 0.0), angular_velocity=w)
    s.add_revolute(a, b, (0.15, 0.0, 0.0), (0.0, 0.0, 1.0))
    out = s.simulate(0.5, 2e-2, rho_inf=0.8, output_every=10,
                     newton=NewtonOptions(linear_solver="pardiso", tol=1e-12))
    assert out.success and out.stats["n_exact_retries"] > 0
    P, com = out.momentum_linear, out.center_of_mass
    assert np.abs(P - P[0]).max() < 1e-12          # [kg m/s]; the bodies' |L| ~ 0.4 kg m^2/s
    assert np.abs(com - com[0]).max() < 1e-12
    assert out.steps["constraint_violation"].max() < 1e-10


@needs_pardiso
def test_pardiso_solves_an_ill_conditioned_symmetric_matrix_to_round_off():
    """A symmetric indefinite matrix with a near-zero diagonal (1e-9) and condition ~1e3: with
    1x1 pivots alone and the nonsymmetric perturbation threshold its ``L D L^T`` was accepted
    1e-5 off with no pivot reported perturbed; with Bunch-Kaufman pivots and Intel's threshold
    the perturbed pivots are reported and the check sends it to ``L U``: through
    :func:`linalg.factorize` the residual is round-off (1e-12) and the solution the dense one's."""
    rng = np.random.default_rng(0)
    n = 400
    R = sp.random(n, n, density=0.01, random_state=0)
    S = (R + R.T) + sp.diags(1e-9 * rng.random(n)) + sp.diags(rng.random(n - 1) + 1, 1) \
        + sp.diags(rng.random(n - 1) + 1, -1)
    S = sp.csr_matrix((S + S.T) / 2)
    b = rng.standard_normal(n)
    for M in (S, S.tocsc()):
        fac = linalg.factorize(M, "pardiso")
        x = fac.solve(b)
        assert relative_residual(M.indptr, M.indices, M.data, x, b, sp.isspmatrix_csc(M)) <= 1e-12
        assert np.abs(x - np.linalg.solve(S.toarray(), b)).max() <= 1e-10 * np.abs(x).max()


@needs_pardiso
def test_pardiso_sums_duplicate_entries():
    """A CSR matrix with a duplicated entry (its two parts summed, as SciPy reads it) solves
    like its canonical form."""
    A = _saddle_point().tocsr()
    coo = A.tocoo()
    k = int(np.flatnonzero(coo.row == coo.col)[0])
    rows = np.concatenate([coo.row, [coo.row[k]]])
    cols = np.concatenate([coo.col, [coo.col[k]]])
    vals = np.concatenate([coo.data, [0.5]])
    order = np.lexsort((cols, rows))
    indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=A.shape[0]))])
    D = sp.csr_matrix((vals[order], cols[order], indptr), shape=A.shape)
    assert not D.has_canonical_format
    canonical = D.copy()
    canonical.sum_duplicates()
    b = np.random.default_rng(2).standard_normal(A.shape[0])
    x = pardiso.PardisoFactorization(D).solve(b)
    assert np.abs(canonical @ x - b).max() <= 1e-10 * np.abs(b).max() * max(1.0, abs(canonical).max())


def _is_symmetric(A) -> bool:
    """What PARDISO's symmetry test says of ``A`` (structure, then values to round-off)."""
    A = A.tocsr()
    A.sort_indices()
    maps = pardiso.PardisoFactorization._symmetry_maps(A)
    if maps is None:
        return False
    out = np.empty(maps[1].size)
    return symmetric_upper(A.data, A.indptr, maps[0], maps[1], pardiso.SYMMETRY_RTOL,
                           pardiso.SYMMETRY_ATOL, 0.0, out) == 1


def test_telescope_iteration_matrix_is_symmetric(monkeypatch):
    """ANCF shells, rigid brackets and hub, joints and servos: every Newton matrix of 0.2 s of a
    deployment (every body moving) is symmetric to round-off (the shells' tangent is symmetrized
    exactly, the constraint rows and columns have one scale; the rigid bodies' gyroscopic terms
    at these rates are below 1e-14 of the largest entry), so PARDISO may factorize it as
    ``L D L^T``; a hybrid-coordinate petal's gyroscopic coupling makes it nonsymmetric once the
    petal moves."""
    from petalsim.fdst.inputs import build_checked
    sc = ps.get_preset("all-petals").updated(COARSE)
    made = []

    def recording(A, *args, **kwargs):
        made.append(_is_symmetric(A))
        return linalg.factorize(A, *args, **kwargs)
    monkeypatch.setattr(newton, "factorize", recording)         # the Newton matrices'
    seen = {}
    for name, scenario in (("ancf", sc), ("hcm", sc.updated({"petals": {"A1": {"method": "hcm"}}}))):
        made.clear()
        p = build_checked(scenario).system.compile()
        integ = Integrator(p, GeneralizedAlpha(0.8), NewtonOptions(linear_solver="superlu", factorization_cost=1.0))
        assert integ.run(p.q0, p.v0, 0.2, 2e-3, 100).status.success
        assert len(made) >= 2
        seen[name] = list(made)
    assert set(seen["ancf"]) == {True}
    # the hybrid petal's first Newton matrix is at rest (no gyroscopic coupling yet): symmetric
    # to round-off or not; once the petal moves, never
    assert set(seen["hcm"][1:]) == {False}


def test_linear_solver_names_are_checked(monkeypatch):
    with pytest.raises(ps.InputError, match="newton.linear_solver: must be one of auto, superlu, pardiso"):
        NewtonOptions(linear_solver="mumps")
    with pytest.raises(ps.InputError, match="linear_solver: must be one of"):
        ps.get_preset("servo").updated({"simulation": {"linear_solver": "umfpack"}})
    monkeypatch.setattr(mkl_library, "available", lambda: False)
    assert linalg.resolve_linear_solver("auto") == "superlu"
    with pytest.raises(ps.InputError, match=r"'pardiso' needs the optional MKL PARDISO"):
        linalg.resolve_linear_solver("pardiso")


def test_missing_pardiso_is_one_line_before_any_file(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(mkl_library, "available", lambda: False)
    sc = ps.get_preset("servo").updated(COARSE).updated({"simulation": {"linear_solver": "pardiso"}})
    path = tmp_path / "s.toml"
    path.write_text(sc.to_toml())
    from petalsim.cli import main
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "simulation.linear_solver: 'pardiso' needs" in err[0]
    assert not (tmp_path / "out").exists()


@needs_pardiso
def test_pardiso_factors_that_solve_wrong_fall_back_to_superlu(monkeypatch):
    """PARDISO factors whose solves are 1e-3 off in every ordering and form (``L D L^T``, ``L U``,
    minimum degree) fail their check each time: :func:`linalg.factorize` returns SuperLU's,
    which solve the nonsymmetric matrix to 1e-12 of the dense solution."""
    rng = np.random.default_rng(3)
    A = sp.csc_matrix(sp.random(80, 80, density=0.08, random_state=6) + sp.diags(rng.uniform(2, 3, 80)))
    b = rng.standard_normal(80)
    tried = []

    class Wrong(pardiso.PardisoFactorization):
        def solve(self, b):
            tried.append((self.ordering, self.symmetric))
            return (1.0 + 1e-3) * super().solve(b)

    monkeypatch.setattr(pardiso, "PardisoFactorization", Wrong)
    fac = linalg.factorize(A, "pardiso")
    assert isinstance(fac, linalg.Factorization)
    assert [o for o, _ in tried] == ["metis", "amd"]          # (A is not symmetric: no L D L^T)
    x_ref = np.linalg.solve(A.toarray(), b)
    np.testing.assert_allclose(fac.solve(b), x_ref, rtol=0, atol=1e-12 * np.abs(x_ref).max())


def test_superlu_falls_back_to_colamd_when_minimum_degree_is_inaccurate(monkeypatch):
    """SuperLU's first setting (minimum degree, diagonal pivots) is checked on a random
    right-hand side; rejected, the matrix is factorized again with COLAMD and partial pivoting,
    which is kept without a check, and solves to 1e-12 of the dense solution."""
    from petalsim.solvers import superlu
    rng = np.random.default_rng(5)
    A = sp.csc_matrix(sp.random(60, 60, density=0.1, random_state=7) + sp.diags(rng.uniform(1, 2, 60)))
    b = rng.standard_normal(60)
    checked = []

    def rejecting(M, solve, tol, residual=None):
        checked.append(tol)
        return False
    monkeypatch.setattr(superlu, "accurate", rejecting)
    fac = superlu.Factorization(A)
    assert checked == [superlu.Factorization.check_tol]
    assert fac.settings is superlu.ATTEMPTS[-1] and fac.settings["permc_spec"] == "COLAMD"
    x_ref = np.linalg.solve(A.toarray(), b)
    np.testing.assert_allclose(fac.solve(b), x_ref, rtol=0, atol=1e-12 * np.abs(x_ref).max())


@needs_pardiso
def test_pardiso_takes_csc_and_csr_of_a_nonsymmetric_matrix():
    """A nonsymmetric matrix given by columns (solved as the transposed system of its CSC
    arrays) or by rows: the same solution, residual 1e-13; switching formats re-analyses."""
    rng = np.random.default_rng(9)
    A = sp.random(300, 300, density=0.02, random_state=1) + sp.diags(4.0 + rng.random(300))
    A = A + sp.triu(sp.random(300, 300, density=0.01, random_state=2), 1)     # not symmetric
    b = rng.standard_normal(300)
    fac = pardiso.PardisoFactorization(A.tocsc())
    x1 = fac.solve(b)
    x2 = fac.refactor(A.tocsr()).solve(b)
    x3 = fac.refactor(A.tocsc()).solve(b)
    for x in (x1, x2, x3):
        assert np.abs(A @ x - b).max() <= 1e-13 * np.abs(b).max() * 10
    assert fac.refactorizations == 0                  # each format change was a new analysis


@needs_pardiso
def test_pardiso_factors_with_perturbed_pivots_must_be_nearly_exact(monkeypatch):
    """PARDISO factors with perturbed pivots whose residual is 1e-6 (it can reach 1e-4: Newton
    then crawls and cuts steps) are replaced by SuperLU's (after ``L U`` by both orderings fail
    too); exact ones are kept."""
    s, _, _ = _hub_and_plate()
    p = s.compile()
    A = p.iteration_matrix(0.0, p.q0, p.v0, np.zeros(p.n), np.zeros(p.m), 1.0, 0.5, 1e-6, 1.0)

    class Perturbed(pardiso.PardisoFactorization):
        error = 0.0

        def refactor(self, A, symmetric=True):
            super().refactor(A, symmetric)
            self.perturbed_pivots = 2
            return self

        def solve(self, b):
            x = super().solve(b)
            return x * (1.0 + self.error * np.cos(np.arange(x.size)))

    monkeypatch.setattr(pardiso, "PardisoFactorization", Perturbed)
    assert isinstance(linalg.factorize(A, "pardiso"), Perturbed)              # exact: kept
    Perturbed.error = 1e-6
    assert isinstance(linalg.factorize(A, "pardiso"), linalg.Factorization)   # SuperLU


@needs_pardiso
def test_pardiso_factors_that_fail_their_check_are_redone_by_minimum_degree_then_superlu(monkeypatch):
    """Every PARDISO factorization is checked on a random right-hand side; factors that fail it
    (METIS ordering with static pivoting was wrong by 70% on the telescope's first Newton
    matrices) are redone with minimum-degree ordering, then by SuperLU, and the next
    factorization tries METIS again. The solves agree with a dense solve to 1e-12."""
    rng = np.random.default_rng(4)
    A = sp.random(60, 60, density=0.1, random_state=5) + sp.diags(rng.uniform(1, 2, 60))
    A = sp.csr_matrix(A)
    b = rng.standard_normal(60)
    x_ref = np.linalg.solve(A.toarray(), b)
    real = factor_check.accurate
    failing = {"metis"}

    def check(M, solve, tol, residual=None):
        fac = getattr(solve, "__self__", None)
        if getattr(fac, "ordering", None) in failing:
            return False
        return real(M, solve, tol, residual)

    monkeypatch.setattr(pardiso, "accurate", check)
    fac = linalg.factorize(A, "pardiso")
    assert isinstance(fac, pardiso.PardisoFactorization) and fac.ordering == "amd"
    np.testing.assert_allclose(fac.solve(b), x_ref, rtol=0, atol=1e-12 * np.abs(x_ref).max())
    failing.clear()                           # METIS is tried again after a fallback
    again = linalg.factorize(A, "pardiso", previous=fac)
    assert again is not fac and again.ordering == "metis"
    failing.update({"metis", "amd"})
    fac = linalg.factorize(A, "pardiso", previous=again)
    assert isinstance(fac, linalg.Factorization)
    np.testing.assert_allclose(fac.solve(b), x_ref, rtol=0, atol=1e-12 * np.abs(x_ref).max())


def test_factor_check_residual_matches_the_scipy_formula():
    """The compiled check ``max |A x - b| / (|A| |x| + |b|)`` equals the SciPy expression (CSR
    and CSC), and a wrong solution fails :func:`factor_check.accurate` while the right one passes."""
    from petalsim.solvers._residual_numba import relative_residual
    rng = np.random.default_rng(7)
    A = sp.random(200, 200, density=0.05, random_state=8) + sp.diags(rng.uniform(1, 2, 200))
    x, b = rng.standard_normal(200), rng.standard_normal(200)
    ref = np.max(np.abs(A @ x - b) / (abs(A) @ np.abs(x) + np.abs(b)))
    for M in (sp.csr_matrix(A), sp.csc_matrix(A)):
        assert relative_residual(M.indptr, M.indices, M.data, x, b, sp.isspmatrix_csc(M)) == pytest.approx(ref, rel=1e-12)
        lu = linalg.Factorization(M)
        assert factor_check.accurate(M, lu.solve, 1e-10)
        assert not factor_check.accurate(M, lambda r: 1.01 * lu.solve(r), 1e-4)


@needs_pardiso
def test_mkl_runtime_is_found_without_searching_the_tree():
    """The MKL runtime the ``mkl`` wheel installs is found by listing its library folder, and it
    is the library that has PARDISO (pypardiso's own search takes 0.5 s)."""
    import ctypes
    path = mkl_library.mkl_runtime()
    assert path is not None and "mkl_rt" in path
    assert hasattr(ctypes.CDLL(path), "pardiso")


@needs_pardiso
@pytest.mark.parametrize("user", [None, "50"])
def test_mkl_threads_do_not_spin_between_solves(user):
    """Loading PARDISO sets Intel OpenMP's block time to 0 (idle MKL threads spinning for 200 ms
    starve the shell kernel's thread pool), unless the user chose one."""
    import os
    import subprocess
    import sys
    env = {k: v for k, v in os.environ.items() if k != "KMP_BLOCKTIME"}
    if user is not None:
        env["KMP_BLOCKTIME"] = user
    code = ("import os; from petalsim.solvers import mkl_library; mkl_library.library(); "
            "print(os.environ['KMP_BLOCKTIME'])")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, timeout=STARTUP).stdout.strip()
    assert out == (user if user is not None else mkl_library.BLOCKTIME_MS)
