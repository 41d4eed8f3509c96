"""The shell kernel on several threads gives bit-identical forces (every element's arithmetic is
the same; only the split into chunks differs), and the thread settings are validated."""
import numpy as np
import pytest

import petalsim as ps
from petalsim import threads
from petalsim.cli import main
from petalsim.fdst.model import build_model


def test_forces_do_not_depend_on_the_thread_count():
    model = build_model(ps.get_preset("servo")).system.compile()
    group = model.shell_group
    assert group is not None and group.ecoef.shape[0] >= 4 * 64      # enough elements to split
    rng = np.random.default_rng(3)
    q = model.q0 + 1e-4 * rng.standard_normal(model.q0.size)
    v = 1e-2 * rng.standard_normal(model.q0.size)
    try:
        forces = {}
        for n in (1, 2, 3):
            threads.set_threads(n)
            forces[n] = group.forces(q, v)
    finally:
        threads.set_threads(None)
    assert np.abs(forces[1]).max() > 0
    assert np.array_equal(forces[1], forces[2]) and np.array_equal(forces[1], forces[3])


def test_one_shell_gives_the_same_bits_on_any_thread_count():
    # 16 x 16 elements: the forces run in chunks on the threads, the tangent in two parts (each
    # into its own copy of the entries) whatever the thread count
    el = ps.KirchhoffShell(ps.mesh.rectangle(1.0, 1.0, nx=16, ny=16),
                           ps.Laminate.isotropic(70e9, 0.3, 2700.0, 2e-3))
    from petalsim.elements.kirchhoff import tangent_parts
    assert tangent_parts(el.mesh.n_elements).size == 3
    rng = np.random.default_rng(5)
    q = el.q_ref + 1e-3 * rng.standard_normal(el.n_dof)
    v = rng.standard_normal(el.n_dof)
    out = {}
    try:
        for n in (1, 2, 3):
            threads.set_threads(n)
            f, K = el.internal_force_and_tangent(q)
            out[n] = (el.internal_force(q, v, 1e-4), f, K.toarray())
    finally:
        threads.set_threads(None)
    for n in (2, 3):
        assert all(np.array_equal(a, b) for a, b in zip(out[1], out[n]))
    f_ref, K_ref = el._evaluate(q, True, backend="reference")
    assert np.abs(out[1][1] - f_ref).max() <= 1e-12 * np.abs(f_ref).max()
    assert np.abs(out[1][2] - K_ref.toarray()).max() <= 1e-12 * np.abs(K_ref.toarray()).max()


def test_nested_parallel_regions_run_inline():
    # chunks requested from inside a parallel region run on that thread (no pool worker waits on
    # a task queued behind it: three groups each asking for three chunks would otherwise deadlock)
    seen = []
    threads.set_threads(3)
    try:
        def group(i):
            threads.map_chunks(lambda a, b: seen.append((i, a, b)), 300, min_chunk=1)
        threads.run_balanced(group, [1.0, 1.0, 1.0])
    finally:
        threads.set_threads(None)
    assert sorted(seen) == [(0, 0, 300), (1, 0, 300), (2, 0, 300)]


def test_thread_count_sources(monkeypatch):
    monkeypatch.setenv("PETALSIM_THREADS", "3")
    assert threads.get_threads() == 3
    threads.set_threads(1)
    try:
        assert threads.get_threads() == 1
    finally:
        threads.set_threads(None)
    monkeypatch.delenv("PETALSIM_THREADS")
    assert threads.get_threads() == threads.available_cores() >= 1
    monkeypatch.setenv("PETALSIM_THREADS", "zero")
    with pytest.raises(ps.InputError, match="PETALSIM_THREADS: must be an integer >= 1"):
        threads.get_threads()


def test_cli_rejects_a_bad_thread_count(tmp_path, capsys):
    assert main(["run", "--preset", "servo", "--out", str(tmp_path / "o"), "--threads", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--threads: must be an integer >= 1" in err[0]
    assert not (tmp_path / "o").exists()
