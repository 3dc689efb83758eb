"""The scenario package's layout: imports point one way (no cycle, function-local
imports included), each module is small and says what it is, and importing a scenario
never imports the simulation."""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "pipeline" / "scenario"


def _module(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Every module a file imports, anywhere in it (top level, functions, TYPE_CHECKING)."""
    me = _module(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            for a in node.names:  # ``from . import overrides``: a submodule, not the package
                sub = f"{mod}.{a.name}"
                out.add(sub if (ROOT / Path(*sub.split("."))).with_suffix(".py").exists()
                        else mod)
    return out


def _graph() -> dict[str, set[str]]:
    files = sorted(PKG.glob("*.py"))
    names = {_module(f) for f in files}
    return {_module(f): {m for m in _imports(f) if m in names and m != _module(f)}
            for f in files}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def test_scenario_imports_have_no_cycle():
    graph = _graph()
    assert "pipeline.scenario.series" in graph and "pipeline.scenario.model" in graph
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))
    # only the package itself imports everything; no module imports the package back
    assert all("pipeline.scenario" not in deps for deps in graph.values())


def test_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_scenario_does_not_import_the_simulation():
    for f in PKG.glob("*.py"):
        outside = {m for m in _imports(f) if m.startswith("pipeline.simulation")}
        assert not outside, (f.name, outside)
    # the initial-state builders point the other way
    deps = _imports(ROOT / "pipeline" / "simulation" / "initial.py")
    assert any(m.startswith("pipeline.scenario") for m in deps)
    code = ("import sys, pipeline.scenario as s\n"
            "assert not any(m.startswith('pipeline.simulation') for m in sys.modules)\n"
            "f = s.initial_water\n"
            "import pipeline.simulation.initial as i\n"
            "assert f is i.initial_water and s.bed_elevation is i.bed_elevation\n"
            "assert s.manning_n is i.manning_n and s.initial_tracer is i.initial_tracer\n")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_modules_are_small_and_documented():
    for f in sorted(PKG.glob("*.py")) + [ROOT / "pipeline" / "simulation" / "initial.py"]:
        text = f.read_text(encoding="utf-8")
        assert len(text.splitlines()) <= 400, f.name
        assert ast.get_docstring(ast.parse(text)), f.name
