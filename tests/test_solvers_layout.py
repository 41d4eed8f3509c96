"""The layout of ``petalsim.solvers``: modules of one concept (none over 400 lines), imports
between them without a cycle and none inside a function (a function-level import of a sibling
hides a cycle; only the compiled kernels are imported at first use, to load numba late), and the
problem's hooks called as declared by :class:`petalsim.solvers.problem.Problem`, never looked up
by name."""
import ast
import importlib
import inspect
from pathlib import Path

import pytest

import petalsim.solvers
from petalsim.solvers.problem import Problem

FOLDER = Path(petalsim.solvers.__file__).parent
MODULES = sorted(p.stem for p in FOLDER.glob("*.py") if p.stem != "__init__")
#: imported at first use: numba's import is dear, and these are the only modules that need it
LAZY = {"_residual_numba"}


def _sibling_imports(tree):
    """``(module, at_top_level)`` of every import of a sibling module of the package."""
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            names = [node.module] if node.module else [a.name for a in node.names]
            found += [(name.split(".")[0], id(node) in top) for name in names]
    return found


def _graph():
    return {m: _sibling_imports(ast.parse((FOLDER / f"{m}.py").read_text())) for m in MODULES}


def test_no_solver_module_is_over_400_lines():
    lengths = {m: len((FOLDER / f"{m}.py").read_text().splitlines()) for m in MODULES}
    assert max(lengths.values()) <= 400, lengths


def test_solver_modules_import_each_other_without_a_cycle_and_at_module_level():
    graph = _graph()
    assert graph["generalized_alpha"], "the graph sees the facade's imports"
    late = {(m, dep) for m, deps in graph.items() for dep, top in deps if not top and dep not in LAZY}
    assert not late
    edges = {m: {dep for dep, _ in deps if dep in graph} for m, deps in graph.items()}
    state = {}

    def visit(m, path):
        state[m] = "open"
        for dep in edges[m]:
            assert state.get(dep) != "open", f"import cycle: {' -> '.join(path + [dep])}"
            if dep not in state:
                visit(dep, path + [dep])
        state[m] = "done"
    for m in MODULES:
        if m not in state:
            visit(m, [m])


def test_the_integrator_calls_the_problem_hooks_directly():
    """No ``getattr``/``hasattr`` on the problem in the solvers; every method the integrator
    calls on it is declared by :class:`Problem`."""
    declared = {name for name, _ in inspect.getmembers(Problem)} | set(Problem.__annotations__)
    called = set()
    for m in MODULES:
        tree = ast.parse((FOLDER / f"{m}.py").read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                    and node.func.id in ("getattr", "hasattr") and node.args:
                assert ast.unparse(node.args[0]) not in ("self.p", "problem", "self.problem", "integ.p"), \
                    f"{m}: {ast.unparse(node)}"
            if isinstance(node, ast.Attribute) and ast.unparse(node.value) in ("self.p", "problem", "integ.p"):
                called.add(node.attr)
    assert called and called <= declared, called - declared


@pytest.mark.parametrize("name", ["Integrator", "integrate", "NewtonOptions", "StepControl", "GeneralizedAlpha",
                                  "Problem", "State", "StepInfo", "IntegrationRecord", "Factorization",
                                  "SingularMatrixError", "Status", "check_run_arguments"])
def test_the_public_names_stay_importable(name):
    assert getattr(importlib.import_module("petalsim.solvers"), name) is not None
