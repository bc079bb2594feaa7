"""The package's layers import only downwards, with no import cycles (docs/DESIGN.md,
"Layers"): read from the source's import statements, every one of them, also those
inside functions and under ``TYPE_CHECKING``."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: module prefix -> layer, lowest first (the longest matching prefix decides)
LAYERS = {
    "macmujoco.status": 0, "macmujoco.errors": 0, "macmujoco.checks": 0,
    "macmujoco._gl": 0, "macmujoco.assets": 0, "macmujoco.abstract": 0,
    "macmujoco.sim": 1,
    "macmujoco.render": 2,
    "macmujoco.controllers": 3,
    "macmujoco.envs": 4,
    "macmujoco.domains.": 5,  # a domain's own modules
    "macmujoco.domains": 6,  # the list of domains
    "macmujoco.registry": 7, "macmujoco.policies": 7,
    "macmujoco": 8, "macmujoco.cli": 8, "macmujoco.__main__": 8,
}


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(["macmujoco", *parts[1:]] if parts[0] == "assets" else parts)


def _layer(module: str) -> int:
    best = max((p for p in LAYERS if module == p.rstrip(".") or module.startswith(
        p if p.endswith(".") else p + ".")), key=len)
    return LAYERS[best]


def _imports(path: Path) -> set[str]:
    """The macmujoco modules ``path`` imports (``from X import name`` counts as X.name
    when that is a module of the package, else as X)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                out.add(sub if sub in MODULES else node.module)
    return {m for m in out if m == "macmujoco" or m.startswith("macmujoco.")}


FILES = sorted((ROOT / "macmujoco").rglob("*.py"))
MODULES = {_module(f) for f in FILES}
GRAPH = {_module(f): _imports(f) for f in FILES}


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_imports_only_downwards(module):
    up = sorted(m for m in GRAPH[module] if _layer(m) > _layer(module))
    assert not up, f"{module} (layer {_layer(module)}) imports upwards: {up}"


def test_no_domain_imports_another():
    for module, deps in GRAPH.items():
        if module.startswith("macmujoco.domains."):
            own = ".".join(module.split(".")[:3])
            other = sorted(d for d in deps if d.startswith("macmujoco.domains.")
                           and not d.startswith(own + ".") and d != own)
            assert not other, f"{module} imports another domain: {other}"


def test_no_import_cycles():
    graph = {m: {d for d in deps if d in GRAPH and d != m} for m, deps in GRAPH.items()}
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        path.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                cycle = path[path.index(d):] + [d]
                raise AssertionError(f"import cycle: {' -> '.join(cycle)}")
            elif d not in state:
                visit(d)
        path.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
