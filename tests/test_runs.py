"""The run folder: its files spelled once (posecast.runs), and what a run folder given as a checkpoint means."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import posecast
from posecast.errors import InputError
from posecast.runs import RunFolder

PACKAGE = Path(posecast.__file__).resolve().parent
#: the names of a run's files and folders, which only runs.py may spell in code
RUN_NAMES = {"last.pt", "best.pt", "config.yaml", "log.jsonl", "checkpoints", "tensorboard"}


def test_paths_of_a_run(tmp_path):
    run = RunFolder(str(tmp_path))
    assert run.path == tmp_path
    assert run.config == tmp_path / "config.yaml" and run.log == tmp_path / "log.jsonl"
    assert run.last == tmp_path / "checkpoints" / "last.pt" and run.best == tmp_path / "checkpoints" / "best.pt"
    assert run.eval("h36m-3d-256") == tmp_path / "eval" / "h36m-3d-256.json"
    assert run.lock == tmp_path / ".lock" and run.tensorboard == tmp_path / "tensorboard"
    assert run.folders[-1] == tmp_path  # the run folder last: emptied folders go inside out
    assert RunFolder(tmp_path) == run and hash(RunFolder(tmp_path)) == hash(run)  # frozen, a value
    with pytest.raises(AttributeError):
        run.path = tmp_path / "other"


def test_best_or_last_prefers_the_best_weights(tmp_path):
    run = RunFolder(tmp_path)
    assert not run.is_run()
    with pytest.raises(InputError, match=f"{tmp_path}: no checkpoints/best.pt or checkpoints/last.pt"):
        run.best_or_last()
    run.checkpoints.mkdir()
    run.last.write_bytes(b"x")
    assert run.is_run() and run.best_or_last() == run.last
    run.best.write_bytes(b"x")
    assert run.best_or_last() == run.best
    run.last.unlink()  # an imported run: best weights only
    assert run.is_run() and run.best_or_last() == run.best


def test_eval_files_and_the_run_of_a_checkpoint(tmp_path):
    run = RunFolder(tmp_path)
    assert run.eval_files() == []
    for protocol in ("b", "a"):
        run.eval(protocol).parent.mkdir(exist_ok=True)
        run.eval(protocol).write_text("{}")
    assert [p.stem for p in run.eval_files()] == ["a", "b"]
    assert RunFolder.of_checkpoint(run.best) == run
    assert RunFolder.of_checkpoint(tmp_path / "model.pt") is None
    assert RunFolder.of_checkpoint(run.checkpoints / "notes.txt") is None


def _string_constants(path: Path):
    """String literals of a module, docstrings left out (they may name the files to explain them)."""
    tree = ast.parse(path.read_text())
    docstrings = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
        and node.body
        and isinstance(node.body[0], ast.Expr)
        and isinstance(node.body[0].value, ast.Constant)
    }
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            yield node


@pytest.mark.parametrize(
    "path", sorted(p for p in PACKAGE.rglob("*.py") if p.name != "runs.py"), ids=lambda p: str(p.relative_to(PACKAGE))
)
def test_only_runs_spells_the_files_of_a_run(path):
    spelled = [(node.lineno, node.value) for node in _string_constants(path) if node.value in RUN_NAMES]
    assert not spelled, f"{path.relative_to(PACKAGE)} spells run-folder names {spelled}: use posecast.runs.RunFolder"
