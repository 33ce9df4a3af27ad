"""``posecast train``: bad outputs and run folders, damaged checkpoints to resume, damaged stores, overrides, YAML."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import torch

from posecast.config import list_presets
from posecast.errors import InputError

from .kit import (
    CHECKPOINT_DAMAGE,
    FAST,
    Case,
    bad_checkpoint,
    copy_of,
    folder,
    folder_output_cases,
    output_is_input_case,
    s,
    spec_cases,
    store_cases,
    usage,
    write,
)


def _train(*args) -> list[str]:
    """``posecast train`` of the tiny synthetic preset, then ``args`` (overrides, ``--data``, ``--out``, …)."""
    return s("train", "synthetic/rnn-spl", *FAST, *args)


def _imported_run(w, d):
    """A run folder with weights but nothing to resume (e.g. made by ``posecast import``)."""
    folder(d / "run" / "checkpoints")
    shutil.copy(w.ckpt, d / "run" / "checkpoints" / "best.pt")
    write(d / "run" / "log.jsonl", '{"step": 1}\n')


def _blocked(name):
    """A run folder where ``name`` has the wrong kind: a file for a folder, a folder for a file."""

    def setup(w, d):
        folder(d / "run")
        if name.endswith((".jsonl", ".yaml")):
            folder(d / "run" / name)
        else:
            write(d / "run" / name, "a file\n")

    return setup


def _resume_with(kind):
    """A copy of the good run whose ``last.pt`` is a damaged checkpoint of ``kind``."""

    def setup(w, d):
        run = d / "run"
        shutil.copytree(w.run, run)
        bad = bad_checkpoint(kind)(w, d)
        (run / "checkpoints" / "last.pt").unlink()
        if bad.is_dir():
            (run / "checkpoints" / "last.pt").mkdir()
        else:
            shutil.move(bad, run / "checkpoints" / "last.pt")

    return setup


def _nan_in_last(w, d):
    """A copy of the good run whose ``last.pt`` (training state and all) has a NaN weight."""
    shutil.copytree(w.run, d / "run")
    last = d / "run" / "checkpoints" / "last.pt"
    ckpt = torch.load(last, weights_only=True)
    next(v for v in ckpt["model"].values() if v.is_floating_point()).view(-1)[0] = float("nan")
    torch.save(ckpt, last)


def _best_as_last(w, d):
    """A valid checkpoint without training state where ``last.pt`` must be."""
    run = d / "run"
    shutil.copytree(w.run, run)
    shutil.copy(run / "checkpoints" / "best.pt", run / "checkpoints" / "last.pt")


#: training needs the state beside the weights: what the damage says when it is a run's last.pt
RESUME_DAMAGE = {
    **CHECKPOINT_DAMAGE,
    "wrong-shapes": "not a resumable training checkpoint",  # a changed best.pt holds no training state
    "nan-weights": "not a resumable training checkpoint",
    "folder": "nothing to resume",
}

#: override → (the key the line names, the problem)
OVERRIDES = {
    "train.decay_rate=-0.5": ("train.decay_rate", "must lie in (0, 1]"),
    "train.decay_rate=1.5": ("train.decay_rate", "must lie in (0, 1]"),
    "train.clip=-1": ("train.clip", "must not be negative"),
    "train.max_steps=0": ("train.max_steps", "give at least 1 step"),
    "train.lr=nan": ("train.lr", "must be a finite number"),
    "train.lr=0": ("train.lr", "must be positive"),
    "train.lr=inf": ("train.lr", "must be a finite number"),
    "train.min_improvement=-1": ("train.min_improvement", "must lie in [0, 1)"),
    "train.patience=-1": ("train.patience", "must not be negative"),
    "model.rnn.hidden=0": ("model.rnn.hidden", "must be positive"),
    "model.rnn.input_dropout=1.5": ("model.rnn.input_dropout", "must lie in [0, 1)"),
    "model.quaternet.teacher_forcing_decay=0": ("model.quaternet.teacher_forcing_decay", "must lie in (0, 1]"),
    "model.quaternet.norm_penalty=nan": ("model.quaternet.norm_penalty", "must be a finite number"),
    "data.batch_size=0": ("data.batch_size", "must be positive"),
    "train.device=tpu": ("train.device", "expected one of"),
    "eval.validation_frames=-3": ("eval.validation_frames", "must not be negative"),
    "train.lr=fast": ("train.lr", "could not be converted"),
    "model=5": ("'model'", "a section of fields"),
    "train.lrr=1": ("train.lrr", "unknown key"),
    "train.seed=-1": ("train.seed", "must not be negative"),
    "model.spl.tree_seed=-4": ("model.spl.tree_seed", "must not be negative"),
    "train.max_steps=-1": ("train.max_steps", "must not be negative"),
    "eval.validation_frames=5000": ("eval.validation_frames", "must lie in 1..60"),
    "data.windows=sometimes": ("data.windows", "expected one of"),
    "train.loss=l7": ("train.loss", "expected one of"),
    "model.backbone=transformer": ("model.backbone", "expected one of"),
    "model.head=mlp": ("head", "expected one of"),
    "data.representation=euler": ("representation", "expected one of"),
    "data.seed_frames=5000": ("store", "no training sequence has the 5010 frames"),
    "eval.protocol=h36m-srnn": ("protocol", "scores 'h36m'"),
    "name=!!python/object/apply:os.system [touch pwned]": ("'name'", "not a plain YAML value"),
    "data.representation=xyz": ("data.representation=xyz", "rotation protocol amass-spl"),
}


#: what ``train.init_from`` says of each damaged checkpoint (it reads the weights alone: a checkpoint that lacks
#: only its normalizer starts a run well)
INIT_DAMAGE = {
    **{kind: reason for kind, reason in CHECKPOINT_DAMAGE.items() if kind != "missing-entries"},
    "wrong-shapes": "this model needs",
}


def _damaged_log(w, d):
    """A copy of the good run whose log has a line that is no JSON (not the last: that one a full disk may tear)."""
    shutil.copytree(w.run, d / "run")
    log = d / "run" / "log.jsonl"
    lines = log.read_text().splitlines()
    log.write_text("\n".join([lines[0], "{not json", *lines[1:]]) + "\n")


def _no_training_sequence(w, d):
    """A copy of the good store whose training sequences all moved to the test split."""
    shutil.copytree(w.store, d / "store")
    index = json.loads((d / "store" / "index.json").read_text())
    for record in index["sequences"]:
        record["split"] = "test" if record["split"] == "train" else record["split"]
    (d / "store" / "index.json").write_text(json.dumps(index))


#: config text → (what the line names, the problem)
YAMLS = {
    "model-number": ("model: 5\n", "'model'", "a section of fields"),
    "train-list": ("train: [1, 2]\n", "'train'", "a section of fields"),
    "not-a-mapping": ("- a\n", "cfg.yaml", "must be a YAML mapping"),
    "bad-yaml": ("train: {lr: [\n", "cfg.yaml", "not a YAML config"),
    "base-number": ("base: 7\n", "'base'", "a preset name or YAML file"),
    "binary": (b"\xff\xfe\x00garbage", "cfg.yaml", "not a YAML config"),
    "unknown-base": ("base: nope/nothing\n", "nope/nothing", "unknown preset"),
    # read as no keys, these trained the defaults without a word
    "empty": ("", "cfg.yaml", "the config file is empty"),
    "comments-only": ("# a config to fill in\n\n", "cfg.yaml", "the config file is empty"),
    "empty-mapping": ("{}\n", "cfg.yaml", "the config file is empty"),
}

_RESUME = ("train", "--resume")

#: lock files held open for the rest of the session by the case that plays another training process
_HELD: list[int] = []


def _interrupted_before_the_first_checkpoint(w, d):
    """What a run killed before its first last.pt leaves: its config and the first lines of its log."""
    write(d / "run" / "config.yaml", (w.run / "config.yaml").read_text())
    write(d / "run" / "log.jsonl", '{"step": 1, "loss": 0.5}\n')


def _trained_by_another_process(w, d):
    """A run whose lock another process holds (here another open file of this one: flock sees two holders)
    while it trains, before its first checkpoint: resuming it must say so, not "nothing to resume"."""
    import fcntl
    import os

    _interrupted_before_the_first_checkpoint(w, d)
    fd = os.open(d / "run" / ".lock", os.O_RDWR | os.O_CREAT)
    os.pwrite(fd, b"4242\n", 0)
    fcntl.flock(fd, fcntl.LOCK_EX)
    _HELD.append(fd)


CASES = [
    *folder_output_cases("train", lambda w, o: _train("--data", w.store, "--out", o, "--no-progress", "--no-eval")),
    output_is_input_case(
        "train", lambda w, d: _train("--data", d / "s", "--out", d / "s"), copy_of("store", "s"), "--out"
    ),
    *(
        Case(
            f"train-run-folder-{name}-blocked",
            lambda w, d: _train("--data", w.store, "--out", d / "run", "--no-progress"),
            f"run/{name}",
            reason,
            setup=_blocked(name),
        )
        for name, reason in (
            ("checkpoints", "must be a folder"),
            ("eval", "must be a folder"),
            ("log.jsonl", "must be a file"),
            ("config.yaml", "must be a file"),
        )
    ),
    Case(
        "train-into-a-folder-with-weights",
        lambda w, d: _train("--data", w.store, "--out", d / "run"),
        "best.pt",
        "no last.pt to resume",
        setup=_imported_run,
    ),
    *(
        Case(
            f"train-resume-checkpoint-{kind}",
            lambda w, d: s(*_RESUME, d / "run", "--no-progress", "--no-eval"),
            "last.pt",
            reason,
            setup=_resume_with(kind),
        )
        for kind, reason in RESUME_DAMAGE.items()
    ),
    Case(
        "train-resume-interrupted-before-the-first-checkpoint",
        lambda w, d: s(*_RESUME, d / "run", "--no-progress", "--no-eval"),
        "run: the run was interrupted before its first checkpoint",
        "nothing to resume",
        setup=_interrupted_before_the_first_checkpoint,
    ),
    Case(
        "train-resume-while-another-process-trains",
        lambda w, d: s(*_RESUME, d / "run", "--no-progress", "--no-eval"),
        "run: another posecast process (pid 4242)",
        "is training this run now",
        setup=_trained_by_another_process,
    ),
    Case(
        "train-resume-nan-in-last",
        lambda w, d: s(*_RESUME, d / "run", "--no-progress", "--no-eval"),
        "last.pt",
        "holds NaN or infinite weights",
        setup=_nan_in_last,
    ),
    Case(
        "train-resume-best-as-last",
        lambda w, d: s(*_RESUME, d / "run", "--no-progress", "--no-eval"),
        "last.pt",
        "not a resumable training checkpoint",
        setup=_best_as_last,
    ),
    *store_cases("train", lambda w, d: _train("--data", d / "store", "--out", d / "newrun", "--no-progress")),
    *spec_cases(
        "train",
        lambda w, d: _train(
            "data.dataset=bvh",
            "eval.protocol=bvh-spl",
            "--data",
            d / "store",
            "--out",
            d / "run",
            "--no-progress",
        ),
    ),
    *(
        Case(
            f"train-override-{item}",
            lambda w, d, o=item: _train(o, "--data", w.store, "--out", d / "run", "--no-progress"),
            where,
            reason,
        )
        for item, (where, reason) in OVERRIDES.items()
    ),
    *(
        []
        if torch.cuda.is_available()
        else [
            Case(
                "train-device-cuda-on-cpu-build",
                lambda w, d: _train("train.device=cuda", "--data", w.store, "--out", d / "run"),
                "train.device=cuda",
                "finds no CUDA device",
            )
        ]
    ),
    *(
        Case(
            f"train-init-from-checkpoint-{kind}",
            lambda w, d: _train("train.init_from=" + str(d / "bad.pt"), "--data", w.store, "--out", d / "run"),
            "bad.pt",
            reason,
            setup=bad_checkpoint(kind),
        )
        for kind, reason in INIT_DAMAGE.items()
    ),
    Case(
        "train-init-from-missing",
        lambda w, d: _train("train.init_from=" + str(d / "none.pt"), "--data", w.store, "--out", d / "run"),
        "none.pt",
        "no such checkpoint or run folder",
    ),
    Case(
        "train-init-from-run-folder-without-checkpoints",
        lambda w, d: _train("train.init_from=" + str(folder(d / "old")), "--data", w.store, "--out", d / "run"),
        "old",
        "no checkpoints/best.pt",
    ),
    Case(
        "train-resume-damaged-log",
        lambda w, d: s(*_RESUME, d / "run", "train.max_steps=6", "--no-progress", "--no-eval"),
        "log.jsonl:2",
        "the run log is damaged",
        setup=_damaged_log,
    ),
    Case(
        "train-simlpe-seed-shorter-than-its-frames",
        lambda w, d: _train(
            "model.backbone=simlpe", "model.head=dense", "data.seed_frames=10", "--data", w.store, "--out", d / "run"
        ),
        "data.seed_frames=10",
        "give data.seed_frames >= 50",
    ),
    Case(
        "train-store-no-training-sequence",
        lambda w, d: _train("--data", d / "store", "--out", d / "run", "--no-progress"),
        "store",
        "no training sequences",
        setup=_no_training_sequence,
    ),
    Case(
        "train-resume-with-bad-override",
        lambda w, d: s(*_RESUME, d / "run", "train.clip=-2", "--no-progress"),
        "train.clip",
        "must not be negative",
        setup=copy_of("run", "run"),
    ),
    *(
        Case(
            f"train-yaml-{kind}",
            lambda w, d: s("train", d / "cfg.yaml", "--data", w.store, "--out", d / "run", "--no-progress"),
            where,
            reason,
            setup=lambda w, d, t=text: write(d / "cfg.yaml", t),
        )
        for kind, (text, where, reason) in YAMLS.items()
    ),
    Case(
        "train-yaml-missing",
        lambda w, d: s("train", d / "none.yaml", "--data", w.store, "--out", d / "run"),
        "none.yaml",
        "no such config file",
    ),
    Case(
        "train-unknown-preset",
        lambda w, d: s("train", "amass/nothing", "--data", w.store, "--out", d / "run"),
        "amass/nothing",
        "unknown preset",
    ),
    Case(
        "train-unknown-preset-near-miss",
        lambda w, d: s("train", "synthetic/rnn-spll", "--data", w.store, "--out", d / "run"),
        "synthetic/rnn-spll",
        "did you mean 'synthetic/rnn-spl'?",
    ),
    *usage(
        "train",
        {
            "nothing": (["train"], "PRESET_OR_YAML", "train needs"),
            "resume-nothing": (["train", "--resume", "MISSING"], "last.pt", "nothing to resume"),
            "run-exists": (
                ["train", "synthetic/rnn-spl", "--data", "STORE", "--out", "RUN"],
                "run",
                "holds a run already",
            ),
            "out-empty": (["train", "synthetic/rnn-spl", "--data", "STORE", "--out="], "--out", "is empty"),
            "resume-empty": (["train", "--resume="], "--resume", "is empty"),
            "data-a-file": (
                ["train", "synthetic/rnn-spl", "--data", "PREDS", "--out", "NEWRUN"],
                "preds.npz",
                "not a prepared store",
            ),
        },
    ),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input(case, check_bad_input):
    check_bad_input(case)


def test_a_full_disk_at_the_first_checkpoint_leaves_no_run(w, tmp_path, monkeypatch, capsys):
    """The config and the log are written, then the disk fills: no config, log or best.pt of the run stays."""
    from posecast.cli import main
    from posecast.fileio import WriteError
    from posecast.training import trainer

    def full(path, obj):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_bytes(b"half a checkpoint")  # what a writer without atomic replace would leave
        raise WriteError(f"{path}: cannot write (No space left on device)")

    monkeypatch.setattr(trainer, "save_torch_file", full)
    run = tmp_path / "run"
    assert main(_train("--data", str(w.store), "--out", str(run), "--no-progress", "--no-eval")) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "No space left on device" in lines[0], lines
    assert not run.exists(), sorted(str(p) for p in run.rglob("*"))


@pytest.mark.parametrize("preset", list_presets())
def test_every_preset_passes_the_start_up_checks(preset):
    """The checks that refuse a config before anything is written refuse no shipped preset, but those of released
    weights that posecast imports and does not train (STARS), which say so and name `posecast import`."""
    from posecast.config import load_config
    from posecast.models import model_entry
    from posecast.training.experiment import _check_config  # the one start-up check of a config

    cfg = load_config(preset)
    importer = model_entry(cfg.model.backbone).importer
    try:
        _check_config(cfg)
    except InputError as err:
        assert importer is not None and f"posecast import {cfg.model.backbone}" in str(err), err
