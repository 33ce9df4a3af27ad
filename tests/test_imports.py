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


# ------------------------------------------------------------------------------- no import cycle


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    return ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)


MODULES = {_module_name(path): path for path in FILES}


def _lazy_homes(package: str) -> dict[str, str]:
    """``{name: module}`` of a package whose ``__init__`` exports lazily (``posecast.lazy.lazy_exports``)."""
    path = MODULES.get(package)
    if path is None or path.name != "__init__.py":
        return {}
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "lazy_exports":
            return {name: module for module, names in ast.literal_eval(node.args[1]).items() for name in names}
    return {}


def _runs_at_import(statements):
    """The import statements a module runs when it is imported: not those inside functions or under
    ``if TYPE_CHECKING:``, but those of classes, ``try``, ``with`` and other ``if`` blocks."""
    for node in statements:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        elif isinstance(node, ast.If):
            checking = "TYPE_CHECKING" in (getattr(node.test, "id", None), getattr(node.test, "attr", None))
            yield from _runs_at_import(([] if checking else node.body) + node.orelse)
        elif isinstance(node, ast.Try):
            yield from _runs_at_import(
                node.body + [s for h in node.handlers for s in h.body] + node.orelse + node.finalbody
            )
        elif isinstance(node, (ast.ClassDef, ast.With, ast.For, ast.While)):
            yield from _runs_at_import(node.body)


def _module_imports(module: str) -> set[str]:
    """The posecast modules that importing ``module`` imports first: each one named, through a lazy package
    to the module that holds the name, and the packages above it (Python runs their ``__init__`` first)."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()

    def add(target: str) -> None:
        if target not in MODULES:
            return
        found.add(target)
        parts = target.split(".")
        found.update(
            parent
            for parent in (".".join(parts[:i]) for i in range(1, len(parts)))
            if module != parent and not module.startswith(parent + ".")  # its own packages are running already
        )

    for node in _runs_at_import(ast.parse(path.read_text()).body):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name)
            continue
        base = node.module or ""
        if node.level:  # a relative import
            base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + [base] * bool(base))
        homes = _lazy_homes(base)
        for alias in node.names:
            if f"{base}.{alias.name}" in MODULES:
                add(f"{base}.{alias.name}")
            else:
                add(base)
                add(homes.get(alias.name, ""))
    found.discard(module)
    return found


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` as a path ``[a, b, …, a]``, or None (depth-first search, three colours)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        path.pop()
        state[node] = 2
        return None

    return next((found for node in sorted(graph) if node not in state and (found := visit(node))), None)


def test_no_module_imports_itself_round_a_cycle():
    """A module-level import cycle (inside a package: the layers above forbid one across) leaves a module
    half initialised for whichever side is imported first; none may exist, nor an import in a function that
    only dodges one (function-level imports keep start-up light, each says so)."""
    graph = {module: _module_imports(module) for module in MODULES}
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))


def test_the_cycle_check_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None
    tree = ast.parse("import x\ndef f():\n    import y\nif TYPE_CHECKING:\n    import z\nelse:\n    import w\n")
    assert [alias.name for node in _runs_at_import(tree.body) for alias in node.names] == ["x", "w"]
