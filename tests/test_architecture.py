"""The package's structure: every module imports, the import graph has no cycle, the presets load
without Numba, and no dead code is left.

The graph is static: every ``import`` and ``from ... import`` of a petalsim module, at module
level or inside a function, read from the source's syntax tree. ``from package import name``
counts as an import of ``package.name`` when that is a module, else of ``package``.
"""
from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import petalsim

SRC = Path(petalsim.__file__).resolve().parent
ROOT = SRC.parent.parent
TIMEOUT = 300          # [s] for each child interpreter (a hung child fails instead of blocking CI)

#: module pairs (importer, imported) allowed to close a cycle, each with the reason; none today
ALLOWED_EDGES: set[tuple[str, str]] = set()


def module_names() -> dict[str, Path]:
    """Every module of petalsim: dotted name -> file."""
    names = {}
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC.parent).with_suffix("")
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        names[".".join(parts)] = path
    return names


def _absolute(module: str, is_package: bool, level: int, target: str | None) -> str:
    base = module.split(".") if is_package else module.split(".")[:-1]
    if level > 1:
        base = base[:len(base) - (level - 1)]
    return ".".join(base + ([target] if target else []))


def import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Importer -> the petalsim modules it imports anywhere in its source."""
    graph = {}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        edges = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                edges |= {a.name for a in node.names if a.name.split(".")[0] == "petalsim"}
            elif isinstance(node, ast.ImportFrom):
                base = (_absolute(name, is_package, node.level, node.module) if node.level
                        else node.module or "")
                if base.split(".")[0] != "petalsim":
                    continue
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    edges.add(sub if sub in modules else base)
        graph[name] = {m for m in edges if m in modules and m != name}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of modules (first == last), or None."""
    state: dict[str, int] = {}           # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def _without_allowed(graph):
    return {m: {n for n in deps if (m, n) not in ALLOWED_EDGES} for m, deps in graph.items()}


def _python(code: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args, "-c", code], capture_output=True, text=True,
                          timeout=TIMEOUT, cwd=ROOT)


def test_every_module_imports_in_a_fresh_interpreter():
    names = sorted(set(module_names()) - {"petalsim.__main__"})      # (that one runs the CLI)
    code = ("import importlib, json, sys\n"
            f"bad = {{}}\nfor m in {names!r}:\n"
            "    try:\n        importlib.import_module(m)\n"
            "    except Exception as exc:\n        bad[m] = f'{type(exc).__name__}: {exc}'\n"
            "print(json.dumps(bad))")
    proc = _python(code)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.splitlines()[-1]) == {}


def test_the_import_graph_has_no_cycle():
    graph = import_graph(module_names())
    assert find_cycle(_without_allowed(graph)) is None
    # every allowed pair is still an edge of the graph (an allowance left over hides nothing)
    assert all(b in graph[a] for a, b in ALLOWED_EDGES), ALLOWED_EDGES


def test_the_cycle_finder_finds_a_cycle_through_a_function_level_import(tmp_path):
    """The graph reads imports inside functions; a two-module cycle is found."""
    (tmp_path / "petalsim").mkdir()
    (tmp_path / "petalsim" / "__init__.py").write_text("")
    (tmp_path / "petalsim" / "a.py").write_text("from . import b\n")
    (tmp_path / "petalsim" / "b.py").write_text("def f():\n    from .a import g\n")
    modules = {"petalsim": tmp_path / "petalsim" / "__init__.py",
               "petalsim.a": tmp_path / "petalsim" / "a.py", "petalsim.b": tmp_path / "petalsim" / "b.py"}
    graph = import_graph(modules)
    assert graph["petalsim.b"] == {"petalsim.a"} and graph["petalsim.a"] == {"petalsim.b"}
    assert find_cycle(graph) in (["petalsim.a", "petalsim.b", "petalsim.a"],
                                 ["petalsim.b", "petalsim.a", "petalsim.b"])


def _import_times(module: str) -> dict[str, int]:
    """``-X importtime`` of ``import module`` in a fresh interpreter: module -> cumulative [us]."""
    proc = _python(f"import sys, {module}; print('numba' in sys.modules)", "-X", "importtime")
    assert proc.returncode == 0, proc.stderr
    times = {}
    for line in proc.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            _, cumulative, name = (field.strip() for field in line.removeprefix("import time:").split("|"))
            if cumulative.isdigit():
                times[name] = int(cumulative)
    return times | {"numba loaded": proc.stdout.strip() == "True"}


def test_the_presets_load_without_numba():
    """``import petalsim.fdst.presets`` (what ``petalsim presets`` and scenario validation need)
    loads neither Numba nor the package's compiled kernels."""
    times = _import_times("petalsim.fdst.presets")
    assert "petalsim.fdst.presets" in times
    assert times["numba loaded"] is False
    assert "numba" not in times
    assert not [m for m in times if m.startswith("petalsim.") and "_numba" in m]


def test_the_package_root_is_lazy():
    """``import petalsim`` loads only its version; the public names still resolve and are listed."""
    proc = _python("import sys, petalsim as ps\n"
                   "loaded = sorted(m for m in sys.modules if m.startswith('petalsim.'))\n"
                   "print(loaded, 'run' in dir(ps), callable(ps.run), ps.System.__name__)")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["['petalsim._version']", "True", "True", "System"]


def test_no_dead_code():
    """vulture over the package, the tests and the benchmarks: nothing unused at 60% confidence
    but the names of tests/vulture_whitelist.py (public API and record fields read by users)."""
    package = str(SRC.relative_to(ROOT))          # vulture reports paths relative to its folder
    proc = subprocess.run([sys.executable, "-m", "vulture", package, "tests", "benchmarks",
                           "tests/vulture_whitelist.py", "--min-confidence", "60"],
                          capture_output=True, text=True, timeout=TIMEOUT, cwd=ROOT)
    assert proc.returncode in (0, 3), proc.stderr          # 3: vulture found something
    found = [ln for ln in proc.stdout.splitlines() if ln.startswith(package)]
    assert found == [], "\n".join(found)
