"""The compiled shell kernel against the reference implementation.

``petalsim.elements.shell_numpy.element_forces`` is the vectorized NumPy formulation the element is specified
by (finite-difference tangent, rigid motion, invariance, patch tests: test_shell_element.py); the
Numba kernel must reproduce its forces, damping forces and tangent to round-off.
"""
import numpy as np
import pytest
import scipy.sparse as sp

import petalsim as ps
from petalsim.elements import kirchhoff
from petalsim.elements.kirchhoff import KirchhoffShell

BACKENDS = ["numba"]


def _surface(U, V):
    """Doubly curved, non-orthogonal chart map (as in test_shell_element.py, more warped)."""
    R = 1.5
    th = U / R
    X = np.column_stack([R * np.sin(th), V + 0.2 * U * V, R * np.cos(th) + 0.3 * V ** 2])
    Xu = np.column_stack([np.cos(th), 0.2 * V, -np.sin(th)])
    Xv = np.column_stack([0 * U, 1 + 0.2 * U, 0.6 * V])
    return X, Xu, Xv


@pytest.fixture(scope="module")
def mesh():
    rng = np.random.default_rng(42)
    u = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0.05, 0.95, 3)]))
    v = np.sort(np.concatenate([[0.0, 0.8], rng.uniform(0.05, 0.75, 2)]))
    return ps.mesh.structured(u, v, _surface)          # 4 x 3 uneven elements


@pytest.fixture(scope="module")
def laminates(mesh):
    """One unsymmetric laminate per element (B != 0, ABD varying over the mesh)."""
    ply = ps.materials.T300_5208
    rng = np.random.default_rng(7)
    return [ps.Laminate([(ply, 0.25e-3, a) for a in np.radians(rng.uniform(-90, 90, 3))])
            for _ in range(mesh.n_elements)]


def _rel(a, b) -> float:
    a = a.toarray() if hasattr(a, "toarray") else a
    b = b.toarray() if hasattr(b, "toarray") else b
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("quadrature", ["full", 3])
@pytest.mark.parametrize("curvature", ["exact", "ignored"])
@pytest.mark.parametrize("membrane", ["assumed", "compatible"])
def test_fast_kernels_match_reference(mesh, laminates, quadrature, curvature, membrane, backend):
    el = KirchhoffShell(mesh, laminates, curvature=curvature, quadrature=quadrature, membrane=membrane)
    rng = np.random.default_rng(3)
    q = el.q_ref + 0.05 * rng.standard_normal(el.n_dof)       # large, non-smooth deformation
    f_ref, K_ref = el._evaluate(q, True, backend="reference")
    f, K = el._evaluate(q, True, backend=backend)
    assert _rel(f, f_ref) < 1e-12
    assert _rel(K, K_ref) < 1e-12
    assert K.shape == K_ref.shape and K.has_sorted_indices
    np.testing.assert_array_equal(K.indptr, K_ref.indptr)
    np.testing.assert_array_equal(K.indices, K_ref.indices)
    assert abs(K - K.T).max() == 0.0                             # symmetric by construction
    f_only = el._evaluate(q, False, backend=backend)[0]
    assert _rel(f_only, f_ref) < 1e-12
    v = rng.standard_normal(el.n_dof)
    fd_ref = el._evaluate(q, False, v, 3e-4, backend="reference")[0]
    assert _rel(el._evaluate(q, False, v, 3e-4, backend=backend)[0], fd_ref) < 1e-12
    d_ref = el._evaluate(q, False, v, 3e-4, elastic=False, backend="reference")[0]
    assert _rel(el._evaluate(q, False, v, 3e-4, elastic=False, backend=backend)[0], d_ref) < 1e-12
    assert _rel(fd_ref - f_ref, d_ref) < 1e-10          # elastic + damping = sum of the two


@pytest.mark.parametrize("backend", BACKENDS)
def test_public_methods_use_the_selected_backend(mesh, laminates, backend, monkeypatch):
    monkeypatch.setenv("PETALSIM_KERNEL", backend)
    el = KirchhoffShell(mesh, laminates)
    assert el._backend == backend
    q = el.q_ref + 0.01 * np.random.default_rng(5).standard_normal(el.n_dof)
    f_ref, K_ref = el._evaluate(q, True, backend="reference")
    f, K = el.internal_force_and_tangent(q)
    assert _rel(f, f_ref) < 1e-12 and _rel(K, K_ref) < 1e-12
    assert _rel(el.internal_force(q), f_ref) < 1e-12


def test_backend_selection_is_validated(mesh, laminates, monkeypatch):
    monkeypatch.setenv("PETALSIM_KERNEL", "fortran")
    with pytest.raises(ps.InputError, match="PETALSIM_KERNEL"):
        KirchhoffShell(mesh, laminates)
    monkeypatch.delenv("PETALSIM_KERNEL")
    el = KirchhoffShell(mesh, laminates)
    assert el._backend == "numba"
    with pytest.raises(ps.InputError, match="backend"):
        el._evaluate(el.q_ref, True, backend="fortran")


def test_fast_tangent_matches_finite_differences(mesh, laminates):
    """Independent of the reference: the default kernel's tangent is d f / d q."""
    el = KirchhoffShell(mesh, laminates)
    rng = np.random.default_rng(11)
    q = el.q_ref + 0.05 * rng.standard_normal(el.n_dof)
    _, K = el.internal_force_and_tangent(q)
    dq = rng.standard_normal(el.n_dof)
    h = 1e-6
    df = (el.internal_force(q + h * dq) - el.internal_force(q - h * dq)) / (2 * h)
    assert np.linalg.norm(K @ dq - df) / np.linalg.norm(df) < 1e-6


def test_csr_pattern_is_the_element_graph(mesh, laminates):
    """The block-expanded pattern equals the dof-level pattern of the element matrices."""
    el = KirchhoffShell(mesh, laminates)
    rows = np.repeat(el.edofs, 36, axis=1).ravel()
    cols = np.tile(el.edofs, (1, 36)).ravel()
    ref = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(el.n_dof, el.n_dof)).tocsr()
    ref.sum_duplicates()
    pat = el._pattern
    assert pat.nnz == ref.nnz
    np.testing.assert_array_equal(pat.indptr, ref.indptr)
    np.testing.assert_array_equal(pat.indices, ref.indices)


@pytest.mark.parametrize("backend", BACKENDS + ["reference"])
def test_degenerate_configuration_gives_nan_not_an_exception(backend):
    """All coordinates zero (r_1 x r_2 = 0): non-finite values as in the reference, so a Newton
    solver sees a diverged iterate (rejected step) rather than an exception."""
    iso = ps.Laminate.isotropic(E=1e9, nu=0.3, density=1.0, thickness=1e-3)
    el = KirchhoffShell(ps.mesh.rectangle(1.0, 1.0, nx=2, ny=2), iso)
    q = np.zeros(el.n_dof)
    with np.errstate(all="ignore"):
        f, K = el._evaluate(q, True, backend=backend)
        f_only = el._evaluate(q, False, backend=backend)[0]
    assert not np.isfinite(f).all() and not np.isfinite(K.data).all()
    assert not np.isfinite(f_only).all()
