"""``posecast demo``: the whole main job end to end on a tiny budget, its output folder rules, and
(slow) the full budget, where the trained RNN-SPL must beat zero-velocity."""

import contextlib
import io
import json
import math
import re

import pytest
from PIL import Image

from posecast import demo as demo_module
from posecast.cli import main
from posecast.demo import DEMO_ENTRIES, DEMO_MODELS, GIF_EVERY, GIF_SEED_FRAMES, VERDICT_MS, beats_baseline, run_demo
from posecast.evaluation.protocols import get_protocol

PROTOCOL = get_protocol("amass-spl")
RUNS = (*(name for name, _, _ in DEMO_MODELS), "zero-velocity")
#: "RNN-SPL beats zero-velocity (joint-angle sum, until 400 ms 1.234 vs 2.345, until 1000 ms …)"
VERDICT = re.compile(
    r"^\**(?P<label>\S+) (?P<word>beats|does NOT beat) zero-velocity \(joint-angle sum, (?P<sums>.*)\)\**$"
)


@pytest.fixture(scope="module")
def tiny_demo(tmp_path_factory):
    """``posecast demo --steps 2`` through the command line; returns the folder and what it printed."""
    out = tmp_path_factory.mktemp("demo") / "out"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["demo", "--out", str(out), "--steps", "2", "--seed", "3", "--no-progress"]) == 0
    return out, printed.getvalue()


def _eval(out, run):
    return json.loads((out / "runs" / run / "eval" / "amass-spl.json").read_text())


def test_report_files_exist_and_are_linked(tiny_demo):
    out, printed = tiny_demo
    report = out / "report"
    for name in ("report.md", "pck.png", "errors.png", "prediction.gif", "report-short.csv", "report-long.csv"):
        assert (report / name).is_file() and (report / name).stat().st_size > 0, name
    text = (report / "report.md").read_text()
    for link in ("(pck.png)", "(errors.png)", "(prediction.gif)"):
        assert link in text
    assert "## short term" in text and "## long term" in text
    assert "2 steps of 16 windows (120 + 60 frames)" in text  # what was trained, on what, for how long
    assert "report.md" in printed


def _verdicts(text: str) -> dict[str, tuple[str, list[float]]]:
    """``{label: (word, [model, baseline, model, baseline, …])}`` of the verdict lines in ``text``."""
    found = {}
    for line in text.splitlines():
        if match := VERDICT.match(line.strip()):
            numbers = [float(x) for x in re.findall(r"(\d+\.\d+) vs (\d+\.\d+)", match["sums"]) for x in x]
            found[match["label"]] = (match["word"], numbers)
    return found


def _assert_verdicts_match_the_results(text: str, out) -> None:
    """Each model's printed verdict states the joint-angle sums of its result JSON, and the word follows them."""
    verdicts = _verdicts(text)
    assert set(verdicts) == {label for _, _, label in DEMO_MODELS}, text
    baseline = _eval(out, "zero-velocity")
    for name, _, label in DEMO_MODELS:
        word, numbers = verdicts[label]
        expected = beats_baseline(_eval(out, name), baseline)
        assert list(expected) == list(VERDICT_MS)
        sums = [x for a, b, _ in expected.values() for x in (a, b)]
        assert all(math.isfinite(x) and x > 0 for x in sums), sums
        assert numbers == pytest.approx(sums, abs=5e-4), (label, numbers, sums)
        assert word == ("beats" if all(ok for _, _, ok in expected.values()) else "does NOT beat"), (label, expected)


def test_the_printed_and_reported_verdicts_match_the_result_files(tiny_demo):
    out, printed = tiny_demo
    _assert_verdicts_match_the_results(printed, out)
    _assert_verdicts_match_the_results((out / "report" / "report.md").read_text(), out)


def _losses(run_dir) -> tuple[list[float], list[float]]:
    """The logged training losses and validation values of a run, in step order."""
    log = [json.loads(line) for line in (run_dir / "log.jsonl").read_text().splitlines()]
    return [e["loss"] for e in log if "loss" in e], [e["validation"] for e in log if "validation" in e]


def test_each_trained_run_logged_finite_losses(tiny_demo):
    out, _ = tiny_demo
    for name, _, _ in DEMO_MODELS:
        losses, validation = _losses(out / "runs" / name)
        assert losses and validation, name
        assert all(math.isfinite(x) for x in losses + validation), (name, losses, validation)


@pytest.mark.parametrize("run", RUNS)
def test_each_run_has_a_result_in_the_score_shape(tiny_demo, run):
    out, _ = tiny_demo
    result = _eval(out, run)
    frames = PROTOCOL.target_frames
    assert result["protocol"] == "amass-spl" and result["seed"] == 3
    assert result["n_samples"] == 32  # 8 test sequences of 600 frames, 4 windows of 180 each (stride 120)
    for metric in ("euler", "joint_angle", "positional"):
        assert len(result["per_frame"][metric]) == frames
    assert len(result["per_frame"]["pck"]) == 9 and all(len(v) == frames for v in result["per_frame"]["pck"].values())
    assert set(result["until"]) == {str(h) for h in PROTOCOL.horizons}
    assert all(set(row) == {"euler", "joint_angle", "positional", "auc"} for row in result["until"].values())
    if run != "zero-velocity":
        assert (out / "runs" / run / "checkpoints" / "best.pt").is_file()
        assert (out / "runs" / run / "config.yaml").is_file()


def test_gif_shows_the_seed_second_then_the_predicted_second(tiny_demo):
    out, _ = tiny_demo
    with Image.open(out / "report" / "prediction.gif") as gif:
        assert gif.n_frames == (GIF_SEED_FRAMES + PROTOCOL.target_frames) // GIF_EVERY
        assert gif.size == (3 * 300, 300)  # RNN-SPL, RNN, ground truth side by side, 300 px panels


def test_a_non_empty_folder_is_refused_without_force(tiny_demo, capsys):
    out, _ = tiny_demo
    before = _eval(out, "rnn-spl")
    assert main(["demo", "--out", str(out), "--steps", "1"]) == 2
    assert "--force" in capsys.readouterr().err
    assert _eval(out, "rnn-spl") == before


# the whole tiny demo a second time: 14–37 s on a shared 2-core machine: slow, run by CI's slow step (.ci/run)
@pytest.mark.slow
def test_force_rerun_is_deterministic_and_leaves_other_files(tiny_demo):
    out, _ = tiny_demo
    before = {run: _eval(out, run) for run in RUNS}
    (out / "notes.txt").write_text("mine")
    try:
        run_demo(out, steps=2, seed=3, force=True, echo=lambda line: None)
        assert {run: _eval(out, run) for run in RUNS} == before  # the same seed gives the same numbers
        assert (out / "notes.txt").read_text() == "mine"
        assert sorted(p.name for p in out.iterdir()) == sorted([*DEMO_ENTRIES, "notes.txt"])  # no backup left
    finally:
        (out / "notes.txt").unlink()


def test_a_failure_puts_the_previous_results_back(tmp_path, monkeypatch):
    out = tmp_path / "out"
    for name in DEMO_ENTRIES:
        (out / name).mkdir(parents=True)
        (out / name / "old.txt").write_text(name)

    def broken(*args, **kwargs):
        raise RuntimeError("training broke")

    monkeypatch.setattr(demo_module, "train_experiment", broken)
    with pytest.raises(RuntimeError, match="training broke"):
        run_demo(out, steps=1, num_sequences=10, force=True, echo=lambda line: None)
    assert sorted(p.name for p in out.iterdir()) == sorted(DEMO_ENTRIES)
    assert all((out / name / "old.txt").read_text() == name for name in DEMO_ENTRIES)
    assert [p.name for p in (out / "data").iterdir()] == ["old.txt"]


def test_a_failure_in_a_new_folder_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(demo_module, "train_experiment", lambda *a, **k: (_ for _ in ()).throw(KeyboardInterrupt()))
    with pytest.raises(KeyboardInterrupt):
        run_demo(tmp_path / "new", steps=1, num_sequences=10, echo=lambda line: None)
    assert not (tmp_path / "new").exists()


def test_bad_steps_is_an_input_error(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "x"), "--steps", "0"]) == 2
    assert "--steps" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_full_demo_spl_beats_zero_velocity(tmp_path, seed):
    printed = []
    result = run_demo(tmp_path / "demo", seed=seed, echo=printed.append)
    spl = result.model("rnn-spl")
    verdict = beats_baseline(spl.result, result.baseline)
    assert all(ok for _, _, ok in verdict.values()), verdict
    _assert_verdicts_match_the_results("\n".join(printed), result.out)
    assert _verdicts(result.report.read_text())["RNN-SPL"][0] == "beats"
    for model in result.models:  # the models learned: training loss and validation error went down
        losses, validation = _losses(model.run_dir)
        assert losses[-1] < losses[0] and min(validation) < validation[0], (model.name, losses, validation)
