"""The import direction of docs/architecture.md: a module imports only from lower layers (or its own package)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "posecast"

# layer of each top-level part; data, metrics and models are siblings and must not import each other
LAYERS = {
    "errors": 0, "fileio": 0.5,
    "rotations": 1,
    "skeleton": 2,
    "data": 3, "metrics": 3, "models": 3,
    "viz": 4,
    "forecaster": 5,
    "evaluation": 6,
    "training": 7, "config": 7.5,
    "api": 8, "demo": 8,
    "cli": 9, "__main__": 10, "__init__": 10, "configs": 10,
}  # fmt: skip


def _part(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0].removesuffix(".py")


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("posecast."):
            yield node.module.split(".")[1]
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("posecast."):
                    yield alias.name.split(".")[1]


FILES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_point_down(path):
    part = _part(path)
    assert part in LAYERS, f"{part} has no layer in tests/test_imports.py"
    for imported in _imports(path):
        if imported == part:
            continue
        assert imported in LAYERS, f"{path.name} imports unknown part posecast.{imported}"
        assert LAYERS[imported] < LAYERS[part], f"{path.relative_to(PACKAGE)} ({part}) imports posecast.{imported}, a layer above or beside it"
