"""The direction of dependency, as a test: fuzzyc knows nothing of sim or agents; sim reaches
fuzzyc only through its public API in one module; agents sees the simulator only through
gymnasium; torch and matplotlib are imported only where they are used."""

import ast

import pytest
from paths import REPO


def imports(package: str):
    """(file, imported module) for every import statement in a package."""
    for path in sorted((REPO / package).rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    yield path.relative_to(REPO).as_posix(), alias.name
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                yield path.relative_to(REPO).as_posix(), node.module


def top(module: str) -> str:
    return module.split(".")[0]


def test_fuzzyc_imports_neither_sim_nor_agents():
    bad = [(f, m) for f, m in imports("fuzzyc") if top(m) in ("sim", "agents")]
    assert bad == []


def test_sim_uses_only_fuzzyc_public_api_from_one_module():
    uses = [(f, m) for f, m in imports("sim") if top(m) == "fuzzyc"]
    assert all(m == "fuzzyc" for _, m in uses), uses
    assert {f for f, _ in uses} <= {"sim/reward.py"}
    assert not [(f, m) for f, m in imports("sim") if top(m) == "agents"]


def test_agents_never_imports_sim():
    assert [(f, m) for f, m in imports("agents") if top(m) == "sim"] == []


@pytest.mark.parametrize(
    "heavy, allowed",
    [
        ("torch", ("fuzzyc/compiler/interpret_torch", "fuzzyc/fit/", "agents/")),
        ("matplotlib", ("fuzzyc/plot", "agents/plots", "sim/render", "fuzzyc/commands/plot")),
        ("numba", ("fuzzyc/compiler/loop_numba", "sim/lidar_jit")),
    ],
)
def test_heavy_libraries_only_where_used(heavy, allowed):
    where = {f for package in ("fuzzyc", "sim") for f, m in imports(package) if top(m) == heavy}
    assert {f for f in where if not f.startswith(allowed)} == set()
