"""Every service process loads only what it uses: MuJoCo in sim, CVXPY in grip, matplotlib nowhere.

For each service, everything ``python -m services.<name>`` can import is read
off the source (the import graph of ``test_import_graph``: its package, its
``__main__``, the launcher, and transitively every project module those import,
function-level imports in ``run()`` included), and a fresh interpreter imports
all of it, project modules and the third-party packages their functions import.
Then ``sys.modules`` says which heavy libraries that process would carry.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys

import pytest

from services import SERVICE_NAMES
from tests.unit.test_import_graph import REPO, _is_type_checking, _modules, import_graph

HEAVY = {"mujoco": {"sim", "franka"}, "cvxpy": {"grip", "chain"}, "matplotlib": set()}
"""Heavy library -> the services allowed to load it (franka: the holding postures come from the MuJoCo
scene; chain: it runs grip)."""


def _reachable(service: str) -> set[str]:
    graph = import_graph()
    todo, seen = [f"services.{service}", f"services.{service}.__main__"], set()
    while todo:
        module = todo.pop()
        if module not in seen:
            seen.add(module)
            todo.extend(graph.get(module, ()))
    return seen


def _third_party(modules: set[str]) -> set[str]:
    """Packages outside the project that these modules import anywhere (not under TYPE_CHECKING)."""
    paths = _modules()
    names: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            return
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
        for child in ast.iter_child_nodes(node):
            visit(child)

    for module in modules:
        visit(ast.parse(paths[module].read_text(encoding="utf-8")))
    return {name for name in names if name.split(".")[0] not in ("shared", "services", "__future__")}


def loaded_heavy_libraries(service: str) -> list[str]:
    modules = _reachable(service)
    to_import = sorted(m for m in modules if not m.endswith(".__main__")) + sorted(_third_party(modules))
    script = (
        "import importlib, json, sys\n"
        f"for name in {to_import!r}:\n"
        "    importlib.import_module(name)\n"
        f"print(json.dumps(sorted(n for n in {sorted(HEAVY)!r} if n in sys.modules)))\n"
    )
    result = subprocess.run([sys.executable, "-c", script], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_the_service_closure_holds_what_run_imports():
    grip = _reachable("grip")
    assert {"services.launch", "shared.grip.step", "shared.episode"} <= grip
    assert "cvxpy" in _third_party(grip)
    assert {"services.stage_loop", "shared.stages.planning", "shared.planning"} <= _reachable("hsmm")


@pytest.mark.parametrize("service", SERVICE_NAMES)
def test_a_service_process_loads_only_the_heavy_libraries_it_uses(service):
    loaded = loaded_heavy_libraries(service)
    assert loaded == sorted(name for name, allowed in HEAVY.items() if service in allowed)
