"""Instant --help and list, --version, bare posecast, overrides anywhere, progress lines."""

import argparse
import importlib
import subprocess
import sys
import warnings

import pytest

import posecast
from posecast.cli import _SUMMARIES, COMMAND_MODULES, command_name, main
from posecast.config import list_presets, load_config, preset_value


def _imports_after(argv: list[str]) -> set[str]:
    """The heavy modules loaded by running ``posecast ARGV`` in a fresh interpreter."""
    code = (
        "import sys, contextlib, io\n"
        "from posecast.cli import main\n"
        f"with contextlib.redirect_stdout(io.StringIO()): main({argv!r})\n"
        "print(' '.join(m for m in ('torch', 'matplotlib', 'roma', 'numpy') if m in sys.modules))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(done.stdout.split())


HEAVY = {"torch", "matplotlib", "roma"}


@pytest.mark.parametrize("argv", [["--help"], [], ["list"], ["--version"]])
def test_help_and_list_import_no_torch(argv):
    assert not HEAVY & _imports_after(argv)


@pytest.mark.parametrize("module", COMMAND_MODULES)
def test_every_commands_help_imports_no_torch(module):
    assert not HEAVY & _imports_after([command_name(module), "--help"])


@pytest.mark.parametrize("what", ["presets", "models", "protocols", "datasets"])
def test_the_listings_import_no_torch(what):
    assert not HEAVY & _imports_after(["list", what])


def test_list_models_without_torch_names_kind_representations_and_presets(capsys):
    from posecast.models.manifest import builtin_models

    assert main(["list", "models"]) == 0
    rows = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()[1:] if line.strip()}
    for name, info in builtin_models().items():
        kind = "baseline" if info.baseline else "learned"
        assert f"  {kind}  " in rows[name] and ", ".join(info.representations) in rows[name], rows[name]
    # presets by folder: amass/zero-velocity and h36m/zero-velocity; none trains constant-velocity
    assert rows["zero_velocity"].endswith("  amass 1, h36m 1") and rows["constant_velocity"].endswith("  -")


def test_parameters_go_with_models_only(capsys):
    assert main(["list", "presets", "--parameters"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--parameters" in err and "posecast list models --parameters" in err


def test_summaries_equal_each_commands_help():
    sub = argparse.ArgumentParser().add_subparsers()
    for module in COMMAND_MODULES:
        importlib.import_module(f"posecast.cli.{module}").register(sub)
    helps = {action.dest: action.help for action in sub._choices_actions}
    for module, summary in _SUMMARIES.items():
        assert helps[command_name(module)] == summary, module


def test_version_and_bare_posecast(capsys):
    with pytest.raises(SystemExit):  # argparse's version action exits itself; main() returns its code
        raise SystemExit(main(["--version"]))
    assert capsys.readouterr().out.strip() == f"posecast {posecast.__version__}"
    assert main([]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in ("score", "train", "evaluate", "list", "report", "demo"))


def test_overrides_are_accepted_after_the_options(monkeypatch):
    import posecast.cli.train as train_cli

    seen = {}
    monkeypatch.setattr(train_cli, "run", lambda args: seen.update(spec=list(args.spec)) or 0)
    assert main(["train", "demo/rnn", "--data", "S", "--out", "R", "train.max_steps=3", "model.rnn.hidden=8"]) == 0
    assert seen["spec"] == ["demo/rnn", "train.max_steps=3", "model.rnn.hidden=8"]
    assert main(["train", "--resume", "R", "train.max_steps=3"]) == 0
    assert seen["spec"] == ["train.max_steps=3"]


def test_other_extra_arguments_are_still_errors(capsys, monkeypatch):
    import posecast.cli.train as train_cli

    monkeypatch.setattr(train_cli, "run", lambda args: 0)
    assert main(["train", "demo/rnn", "--out", "R", "--bogus"]) == 2
    assert "unrecognized arguments: --bogus" in capsys.readouterr().err
    assert main(["list", "presets", "x=1"]) == 2  # list takes no overrides


@pytest.mark.parametrize("command", ["baseline", "evaluate", "list"])
def test_commands_have_descriptions(command, capsys):
    assert main([command, "--help"]) == 0
    usage, _, rest = capsys.readouterr().out.partition("\n\n")
    assert rest.split("\n")[0] and not rest.startswith(("positional arguments", "options")), rest[:80]


def test_list_presets_keeps_whole_sentences(capsys):
    assert main(["list", "presets"]) == 0
    lines = capsys.readouterr().out.splitlines()
    row = next(line for line in lines if line.startswith("amass/quaternet-spl"))
    assert row.rstrip().endswith("(docs/models/spl.md#quaternet).")


def test_progress_lines_where_stderr_is_not_a_terminal(tmp_path, capsys):
    from posecast.training.logging import RunLogger

    log = RunLogger(tmp_path, enabled=True, progress=True, total=20)
    log.open(0)
    for step in range(1, 21):
        log.step(step, loss=0.5 / step, lr=1e-3, grad_norm=1.0, epoch=0, every=10)
    log.validation(20, score=0.25, best=0.25, bad_rounds=0)
    log.close()
    err = capsys.readouterr().err.splitlines()
    assert [line.split(" · ")[0] for line in err[:3]] == [
        "train: step 1/20 (5%)",
        "train: step 10/20 (50%)",
        "train: step 20/20 (100%)",
    ]
    assert all("steps/s" in line and "ETA" in line and "lr 0.001" in line for line in err[:3])
    assert err[3] == "train: step 20: validation 0.25 (best 0.25)"


def test_warnings_point_at_the_callers_line():
    from posecast.errors import warn

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warn("skipping walking: missing S5/walking_1.txt")
    assert caught[0].filename == __file__ and caught[0].category is UserWarning


@pytest.mark.data
def test_api_baseline_warnings_point_at_user_code(h36m_dir):
    import posecast.api as pc

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pc.baseline("zero-velocity", protocol="h36m-srnn", data=h36m_dir)
    skipped = [w for w in caught if "skipping" in str(w.message)]
    if not skipped:
        pytest.skip("every H3.6M action is present in this copy")
    assert all(w.filename == __file__ for w in skipped)


@pytest.mark.parametrize(
    "argv", [["render", "{d}", "--out", "{d}/../x.png"], ["export", "bvh", "{d}", "--out", "{d}/../x.bvh"]]
)
def test_a_folder_is_not_reported_as_a_missing_file(tmp_path, capsys, argv):
    folder = tmp_path / "folder"
    folder.mkdir()
    assert main([a.format(d=folder) for a in argv]) == 2
    err = capsys.readouterr().err
    assert "a folder, not a file" in err and "not found" not in err


@pytest.mark.parametrize("preset", list_presets())
def test_a_presets_plain_backbone_is_its_configs(preset):
    # what `list models` reads without the schema is what training builds
    assert preset_value(preset, "model.backbone") == load_config(preset).model.backbone
    assert preset_value(preset, "no.such.key", "absent") == "absent"
