"""The house rules that can be checked mechanically: the layers import downwards only (model
and environment know nothing of the controllers, guidance, loop, analysis or campaigns), the
package has no import cycle, no source file is over 400 lines, and ``import sailnmpc`` has no
side effects."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "sailnmpc"
UPPER = ("control", "guidance", "sim", "analysis", "campaign")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every ``sailnmpc`` module a file imports (at module level or inside functions)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)  # `from pkg import module`
    return {m for m in found if m == "sailnmpc" or m.startswith("sailnmpc.")}


def _graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in SRC.rglob("*.py")}
    return {mod: {m for m in _imports(p) if m in files and m != mod} for mod, p in files.items()}


def _layer(mod: str) -> str:
    return mod.split(".")[1] if "." in mod else ""


def test_model_and_environment_import_nothing_above_them():
    graph = _graph()
    bad = {
        (mod, dep)
        for mod, deps in graph.items()
        if _layer(mod) in ("model", "environment", "core")
        for dep in deps
        if _layer(dep) in UPPER
    }
    assert not bad, sorted(bad)


def test_sensing_sits_between_the_model_and_the_loop():
    graph = _graph()
    bad = {
        (mod, dep)
        for mod, deps in graph.items()
        if _layer(mod) == "sensing"
        for dep in deps
        if _layer(dep) not in ("core", "model", "sensing", "codegen")
    }
    assert not bad, sorted(bad)


def test_core_imports_nothing_of_the_package():
    graph = _graph()
    bad = {(m, d) for m, deps in graph.items() if m.startswith("sailnmpc.core") for d in deps}
    assert not {(m, d) for m, d in bad if not d.startswith("sailnmpc.core")}, sorted(bad)


def test_no_import_cycle():
    graph = _graph()
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(mod: str, path: list[str]) -> None:
        state[mod] = 1
        for dep in sorted(graph[mod]):
            if dep.startswith(mod + "."):  # a package importing its own submodules
                continue
            if state.get(dep) == 1:
                cycle = path[path.index(dep) :] + [dep]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if dep not in state:
                visit(dep, [*path, dep])
        state[mod] = 2

    for mod in sorted(graph):
        if mod not in state:
            visit(mod, [mod])


def test_no_private_imports_across_modules():
    bad = []
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("sailnmpc"):
                bad += [f"{_module_name(path)}: {a.name}" for a in node.names if a.name[0] == "_"]
    assert not bad, bad


def test_no_source_file_over_400_lines():
    long = {
        str(p.relative_to(SRC)): n
        for p in SRC.rglob("*.py")
        if (n := len(p.read_text().splitlines())) > 400
    }
    assert not long, long


def test_import_sailnmpc_is_light_and_keeps_the_matplotlib_backend():
    code = (
        "import sys, matplotlib; matplotlib.use('pdf'); import sailnmpc; "
        "assert matplotlib.get_backend() == 'pdf', matplotlib.get_backend(); "
        "heavy = [m for m in ('casadi', 'pydantic', 'matplotlib.pyplot') if m in sys.modules]; "
        "assert not heavy, heavy; "
        "sailnmpc.load_scenario; "
        "import sailnmpc.api, sailnmpc.analysis.plots, sailnmpc.analysis.animate; "
        "assert matplotlib.get_backend() == 'pdf', matplotlib.get_backend(); "
        "assert 'matplotlib.pyplot' not in sys.modules"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_no_module_outside_envs_imports_gymnasium():
    """The ``[rl]`` extra stays optional: every module but ``sailnmpc.envs`` imports without
    Gymnasium (it is blocked in the subprocess), and ``import sailnmpc`` does not load it."""
    names = sorted(
        m for m in _graph() if m != "sailnmpc.envs" and not m.startswith("sailnmpc.envs.")
    )
    code = (
        "import sys; sys.modules['gymnasium'] = None; import importlib; "
        f"[importlib.import_module(m) for m in {names!r}]; "
        "assert 'gymnasium' not in [m for m, v in sys.modules.items() if v is not None]"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    for path in SRC.rglob("*.py"):
        if "envs" not in path.relative_to(SRC).parts:
            assert "gymnasium" not in path.read_text(), path
