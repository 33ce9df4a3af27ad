"""The import direction of docs/architecture.md: a module imports only from lower layers (or its own package)."""

import ast
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "posecast"

DOCS = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"
ABOVE_ALL = {"__init__", "configs"}  # the package's own __init__ and the YAML presets


def _layers() -> dict[str, int]:
    """The layer of each top-level part, read from the one line of docs/architecture.md that states the order."""
    line = next(line for line in DOCS.read_text().splitlines() if line.startswith("LAYERS:"))
    groups = line.removeprefix("LAYERS:").split("←")
    return {name: level for level, group in enumerate(groups) for name in re.findall(r"`([\w]+)`", group)}


LAYERS = _layers()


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
    if part in ABOVE_ALL:
        return
    assert part in LAYERS, f"{part} has no layer in the LAYERS line of docs/architecture.md"
    for imported in _imports(path):
        if imported == part:
            continue
        assert imported in LAYERS, (
            f"{path.name} imports posecast.{imported}, which has no layer in docs/architecture.md"
        )
        assert LAYERS[imported] < LAYERS[part], (
            f"{path.relative_to(PACKAGE)} ({part}) imports posecast.{imported}, a layer above or beside it"
        )
