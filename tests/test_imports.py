"""The package's import structure: no cycles, light modules without torch, one list of names."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

CODE = Path(__file__).resolve().parents[1] / "code"
REPO = CODE.parent

# Modules that a profile check, the Snakefile, the CLI's parsers and the wind reader import:
# none of them may need torch (nor, through it, the simulator).
LIGHT_MODULES = (
    "windswarm",
    "windswarm.cli",
    "windswarm.config",
    "windswarm.integrity",
    "windswarm.swarm",
    "windswarm.swarm.config",
    "windswarm.studies",
    "windswarm.studies.planning",
    "windswarm.evaluation.metrics",
    "windswarm.evaluation.bootstrap",
    "windswarm.evaluation.reference",
    "windswarm.wind",
    "windswarm.wind.config",
    "windswarm.wind.dataset",
    "windswarm.wind.sampler",
    "windswarm.wind.catalog",
    "windswarm.wind.verify",
    "windswarm.wind.fingerprint",
    "windswarm.wind.release",
    "windswarm.wind.fetch",
)

# Cycles not cut yet, each to be cut by its module's owner: listed so that no new one can
# appear, and checked to still exist so that the lists only shrink. At import time:
IMPORT_TIME_CYCLES: set[tuple[str, ...]] = set()
# closed only by imports inside functions (they run once both modules are loaded):
DEFERRED_CYCLES = {
    *IMPORT_TIME_CYCLES,
    ("windswarm.wind.dataset", "windswarm.wind.generate"),  # generate's open_field
    ("windswarm.wind.bank", "windswarm.wind.sampler"),  # sampler's WindBank forward
}


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted((CODE / "windswarm").rglob("*.py")):
        parts = list(path.relative_to(CODE).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path, modules: dict[str, Path]) -> dict[str, bool]:
    """windswarm modules that ``name`` imports -> whether at import time (not in a function).

    ``from a.b import c`` is an import of ``a.b.c`` where that is a module, else of ``a.b``;
    imports under ``if TYPE_CHECKING:`` never run and are left out.
    """
    tree = ast.parse(path.read_text(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    skipped, deferred = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skipped |= {id(n) for stmt in node.body for n in ast.walk(stmt)}
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            deferred |= {id(n) for n in ast.walk(node) if n is not node}
    out: dict[str, bool] = {}
    for node in ast.walk(tree):
        if id(node) in skipped or not isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        else:
            base = node.module or ""
            if node.level:  # relative: from the package, one level up per extra dot
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            targets = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names
            ]
        for target in targets:
            if target in modules and target != name:
                out[target] = out.get(target, False) or id(node) not in deferred
    return out


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per back edge of a depth-first search (empty: the graph is acyclic)."""
    state: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(u: str) -> None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                found.append([*stack[stack.index(v) :], v])
            elif v not in state:
                visit(v)
        stack.pop()
        state[u] = 2

    for u in sorted(graph):
        if u not in state:
            visit(u)
    return found


def _graph(at_import_only: bool) -> dict[str, set[str]]:
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        imports = _imports(name, path, modules)
        graph[name] = {m for m, eager in imports.items() if eager or not at_import_only}
    return graph


def test_cycle_finder_finds_a_cycle():
    # the check below could fail: a hand-made graph with one cycle and one without
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c", "a"]]
    assert _cycles({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == []


@pytest.mark.parametrize(
    ("at_import_only", "listed"), [(True, IMPORT_TIME_CYCLES), (False, DEFERRED_CYCLES)]
)
def test_no_import_cycle_but_the_listed_ones(at_import_only, listed):
    found = {tuple(sorted(set(c))) for c in _cycles(_graph(at_import_only))}
    assert found <= listed, f"new import cycles: {sorted(found - listed)}"
    assert listed <= found, f"cut, so strike them from the list: {sorted(listed - found)}"


def test_swarm_config_imports_no_controller_code():
    # the cycle config -> controllers -> env -> config is cut: the settings stand alone
    imports = _imports("windswarm.swarm.config", CODE / "windswarm/swarm/config.py", _modules())
    assert imports == {}


@pytest.mark.parametrize("module", LIGHT_MODULES)
def test_light_module_imports_without_torch(module):
    # a fresh interpreter in which `import torch` fails
    code = f"import sys; sys.modules['torch'] = None; import {module}"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-2000:]


def test_swarm_config_checks_a_controller_without_torch():
    code = (
        "import sys; sys.modules['torch'] = None\n"
        "from windswarm.swarm.config import SwarmConfig\n"
        "SwarmConfig(controller='observer'); SwarmConfig(controller='my.module:Mine')\n"
        "try:\n    SwarmConfig(controller='pid')\nexcept ValueError as e:\n    print(e)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "swarm.controller = 'pid': unknown, choose one of tracking, observer" in res.stdout


def test_one_list_of_builtin_controller_names():
    # swarm/config.py's BUILTIN_CONTROLLERS is the list; the registry, the schema files and
    # rules/common.smk must agree with it (a new built-in is added there first)
    from windswarm.swarm.config import BUILTIN_CONTROLLERS
    from windswarm.swarm.controllers import CONTROLLERS

    package = ("windswarm.swarm.controllers", "windswarm.swarm.estimators")
    registered = tuple(name for name, cls in CONTROLLERS.items() if cls.__module__ in package)
    assert registered == BUILTIN_CONTROLLERS
    schema = REPO / "config" / "schema"
    pattern = yaml.safe_load((schema / "swarm.yaml").read_text())["properties"]["controller"]
    names = re.fullmatch(r"\^\(([a-z0-9_|]+)\|\[.*\)\$", pattern["pattern"])
    assert names and tuple(names.group(1).split("|")) == BUILTIN_CONTROLLERS
    classical = yaml.safe_load((schema / "evaluation.yaml").read_text())["properties"]
    assert tuple(classical["classical"]["items"]["enum"]) == BUILTIN_CONTROLLERS
    common = (REPO / "rules" / "common.smk").read_text()
    assert 'controller="|".join(BUILTIN_CONTROLLERS)' in common


def test_registry_order_does_not_depend_on_which_module_loads_first():
    # estimators.py no longer imports controllers.py: loaded first, it must still leave the
    # registry in BUILTIN_CONTROLLERS' order once controllers.py is imported
    code = (
        "import windswarm.swarm.estimators\n"
        "from windswarm.swarm.controllers import CONTROLLERS, TrackingOnly\n"
        "print('|'.join(CONTROLLERS), TrackingOnly.__module__)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-2000:]
    from windswarm.swarm.config import BUILTIN_CONTROLLERS

    assert res.stdout.split() == ["|".join(BUILTIN_CONTROLLERS), "windswarm.swarm.controllers"]
