"""``posecast demo``: the main job on built-in data — generate, train, evaluate, report — with no download.

1. ``DIR/data``: a synthetic SMPL store (:func:`posecast.data.synthetic.write_synthetic_store`).
2. ``DIR/runs/rnn-spl``, ``DIR/runs/rnn``: the presets ``demo/rnn-spl`` and ``demo/rnn`` trained
   with the real trainer; ``DIR/runs/zero-velocity`` holds the baseline's result only.
3. ``RUN/eval/amass-spl.json`` for all three: the amass-spl protocol on the synthetic test split.
4. ``DIR/report``: ``report.md`` with the paper's tables, PCK and error curves, and a GIF of the
   seed, both predictions and the ground truth of one test window.

Everything follows from ``seed`` (data and training), so a run is reproducible on one machine.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from posecast.config import load_config
from posecast.data.frames import frames_at_ms
from posecast.data.store import MotionStore
from posecast.data.synthetic import write_synthetic_store
from posecast.errors import InputError
from posecast.evaluation.protocols import get_protocol
from posecast.evaluation.report import comparison_table, group_runs, load_run, write_report
from posecast.evaluation.resolve import family_of
from posecast.evaluation.runner import baseline_forecaster, evaluate_samples
from posecast.evaluation.samples import ProtocolSamples, protocol_samples
from posecast.evaluation.tables import render_table
from posecast.fileio import write_json
from posecast.forecaster import Forecaster
from posecast.metrics.entries import Metric
from posecast.rotations import expmap_to_rotmat, project_to_rotation
from posecast.runs import RunFolder
from posecast.skeleton import get_skeleton
from posecast.training.config import ExperimentConfig
from posecast.training.experiment import train_experiment

__all__ = [
    "run_demo",
    "DemoResult",
    "DemoModel",
    "DEMO_MODELS",
    "DEMO_PROTOCOL",
    "DEMO_SEQUENCES",
    "DEMO_ENTRIES",
    "beats_baseline",
    "GIF_SEED_FRAMES",
    "GIF_EVERY",
]

DEMO_PROTOCOL = "amass-spl"
#: (run folder name, preset, label in the figures)
DEMO_MODELS = (("rnn-spl", "demo/rnn-spl", "RNN-SPL"), ("rnn", "demo/rnn", "RNN"))
BASELINE = "zero-velocity"
#: synthetic sequences of 10 s: 80 % train, 10 % validation, 10 % test (8 sequences, 32 test windows)
DEMO_SEQUENCES = 80
#: what the demo writes into its folder; nothing else there is touched
DEMO_ENTRIES = ("data", "runs", "report")
#: the GIF shows the last second of the seed, then the predicted second, every 2nd frame (30 fps):
#: GIF frame delays are whole centiseconds, and browsers slow down delays under 20 ms
GIF_SEED_FRAMES, GIF_EVERY = 60, 2
#: the horizons (ms) of the verdict: the paper's short- and long-term ends
VERDICT_MS = (400, 1000)
#: the metric of the verdict (a key of the protocol's family's metrics): its sums until the horizons
VERDICT_METRIC = "joint_angle"


@dataclass(frozen=True)
class DemoModel:
    """One trained model of the demo: its run folder, result and what it cost."""

    name: str
    label: str
    config: ExperimentConfig
    run_dir: Path
    result: dict
    steps: int
    best_step: int
    parameters: int
    forecaster: Forecaster


@dataclass(frozen=True)
class DemoResult:
    """What one demo run made: the folder, report.md, both models, the baseline's result, phase times (s)."""

    out: Path
    report: Path
    models: tuple[DemoModel, ...]
    baseline: dict
    num_test_windows: int
    seconds: dict[str, float] = field(default_factory=dict)

    def model(self, name: str) -> DemoModel:
        return next(m for m in self.models if m.name == name)


def _verdict_metric(protocol: str) -> Metric:
    return family_of(protocol).metrics[VERDICT_METRIC]


def beats_baseline(result: dict, baseline: dict) -> dict[int, tuple[float, float, bool]]:
    """``{ms: (model, baseline, model < baseline)}`` of the joint-angle sums until 400 and 1000 ms."""
    fps = get_protocol(result["protocol"]).fps
    column = _verdict_metric(result["protocol"]).column
    out = {}
    for ms in VERDICT_MS:
        key = str(frames_at_ms(ms, fps))
        a, b = float(result["until"][key][column]), float(baseline["until"][key][column])
        out[ms] = (a, b, a < b)
    return out


def run_demo(
    out: str | os.PathLike = "posecast-demo",
    *,
    steps: int | None = None,
    seed: int = 0,
    force: bool = False,
    num_sequences: int = DEMO_SEQUENCES,
    progress: bool = False,
    echo: Callable[[str], None] = print,
) -> DemoResult:
    """Run the whole demo into ``out``; ``steps`` replaces the presets' training steps (each model).

    An ``out`` that exists and is not empty is refused unless ``force``; then only its ``data``,
    ``runs`` and ``report`` are replaced, and only once the new ones are complete.
    """
    if steps is not None and steps < 1:
        raise InputError(f"--steps must be at least 1, got {steps}")
    out = Path(out)
    clock: dict[str, float] = {}
    start = time.perf_counter()
    with _replacing_entries(out, force=force):
        echo(
            f"posecast demo into {out}: synthetic data, RNN-SPL and RNN training, {DEMO_PROTOCOL} scores, report "
            f"(a few minutes on a CPU)"
        )
        with _timed(clock, "data"):
            store = write_synthetic_store(out / "data", num_sequences=num_sequences, seed=seed)
            samples = protocol_samples(store, DEMO_PROTOCOL)
        echo(
            f"data: {num_sequences} synthetic SMPL sequences (seed {seed}) in {out / 'data'}; "
            f"{len(samples.seed)} {DEMO_PROTOCOL} test windows ({clock['data']:.0f} s)"
        )
        models = []
        for name, preset, label in DEMO_MODELS:
            with _timed(clock, name):
                models.append(
                    _train(name, preset, label, store, samples, out=out, steps=steps, seed=seed, progress=progress)
                )
            echo(
                f"train {label}: {models[-1].steps} steps, best validation at step {models[-1].best_step} "
                f"({clock[name]:.0f} s) -> {models[-1].run_dir}"
            )
        baseline = _evaluate_baseline(samples, out=out, seed=seed)
        groups = _groups(out, models)
        with _timed(clock, "report"):
            report = _write_demo_report(out, groups, models, baseline, samples, store=store, seed=seed, clock=clock)
    clock["total"] = time.perf_counter() - start
    result = DemoResult(out, report, tuple(models), baseline, len(samples.seed), clock)
    for line in _summary(result, groups):
        echo(line)
    return result


# --------------------------------------------------------------------------------------- phases


def _train(
    name: str,
    preset: str,
    label: str,
    store: MotionStore,
    samples: ProtocolSamples,
    *,
    out: Path,
    steps: int | None,
    seed: int,
    progress: bool,
) -> DemoModel:
    overrides = [f"data.store={store.path.resolve()}", f"train.seed={seed}"]
    if steps is not None:
        overrides.append(f"train.max_steps={steps}")
    cfg = load_config(preset, overrides)
    run_dir = out / "runs" / name
    # The test windows are gathered once and shared by both models and the baseline.
    fit = train_experiment(
        cfg,
        run_dir=run_dir,
        progress=progress,
        test_fn=lambda forecaster, _store, _protocol: evaluate_samples(forecaster, samples),
    )
    forecaster = Forecaster.load(run_dir)  # what a user gets back from the run folder
    result = load_run(run_dir, protocol=DEMO_PROTOCOL).result
    parameters = sum(p.numel() for p in forecaster.model.parameters())
    return DemoModel(name, label, cfg, run_dir, result, fit.step, fit.best_step, parameters, forecaster)


def _evaluate_baseline(samples: ProtocolSamples, *, out: Path, seed: int) -> dict:
    run_dir = out / "runs" / BASELINE
    result = {
        **evaluate_samples(
            baseline_forecaster("zero-velocity", skeleton=samples.scoring_skeleton(), protocol=DEMO_PROTOCOL), samples
        ),
        "run": str(run_dir),
        "preset": BASELINE,
        "seed": seed,
    }
    write_json(RunFolder(run_dir).eval(DEMO_PROTOCOL), result)
    return result


def _groups(out: Path, models: list[DemoModel]) -> dict:
    """The three results as ``posecast report`` reads them back from the run folders."""
    folders = [m.run_dir for m in models] + [out / "runs" / BASELINE]
    return group_runs([load_run(folder, protocol=DEMO_PROTOCOL) for folder in folders])


def _write_demo_report(
    out: Path,
    groups: dict,
    models: list[DemoModel],
    baseline: dict,
    samples: ProtocolSamples,
    *,
    store: MotionStore,
    seed: int,
    clock: dict[str, float],
) -> Path:
    report_dir = out / "report"
    tables = {layout: comparison_table(groups, layout=layout) for layout in ("short", "long")}
    window = _most_moving_window(samples)
    gif = _render_window(report_dir / "prediction.gif", models, samples, window=window)
    page = _write_view(report_dir / "view.html", models, samples)
    intro = _description(models, baseline, samples, store=store, seed=seed, clock=clock)
    fps = samples.protocol.fps
    appendix = [
        "## One test window",
        "",
        f"![seed, predictions and ground truth of test window {window}]({gif.name})",
        "",
        f"Test window {window}, the one that moves most: the last {GIF_SEED_FRAMES / fps:g} s of the seed "
        f"in black, then each model's {samples.target.shape[1] / fps:g} s of prediction beside the ground "
        f"truth, at {fps / GIF_EVERY:g} frames a second.",
        "",
        f"[{page.name}]({page.name}): every test window, both models and zero-velocity in an interactive "
        f"3D viewer (open it in a browser; it works offline).",
    ]
    return write_report(
        report_dir,
        groups,
        tables,
        protocol=DEMO_PROTOCOL,
        title="# posecast demo · amass-spl on synthetic data",
        intro=intro,
        appendix=appendix,
    )


def _description(models, baseline, samples, *, store: MotionStore, seed: int, clock) -> list[str]:
    """The few lines of report.md that say what was trained, on what, for how long."""
    splits = {s: len(store.sequences(s)) for s in ("train", "validation", "test")}
    seconds = store.sequences("test")[0].length / store.fps
    lines = [
        f"**Data**: {sum(splits.values())} synthetic SMPL sequences of {seconds:g} s at {store.fps:g} fps (walking, "
        f"running, arm swings, turning; generator seed {seed}): {splits['train']} train, {splits['validation']} "
        f"validation, {splits['test']} test. The amass-spl protocol cuts {len(samples.seed)} test windows of "
        f"{samples.seed.shape[1]} seed + {samples.target.shape[1]} target frames.",
        "",
    ]
    for m in models:
        cfg = m.config
        lines.append(
            f"- **{m.label}** (`{cfg.name}`): {cfg.model.options.cell.upper()} {cfg.model.options.hidden}, "
            f"{_head_text(cfg.model)}, {m.parameters:,} parameters; {m.steps} steps of "
            f"{cfg.data.batch_size} windows ({cfg.data.seed_frames} + {cfg.data.target_frames} frames), "
            f"{cfg.train.loss} loss, Adam lr {cfg.train.lr:g}; the best validation (step {m.best_step}) "
            f"is tested. Trained and tested in {clock[m.name]:.0f} s on {_threads_text()}."
        )
    lines.append("- **zero-velocity**: the last seed pose, repeated.")
    for line in _verdict_lines(models, baseline):
        lines += ["", f"**{line}**"]
    return lines


def _threads_text() -> str:
    n = torch.get_num_threads()
    return f"{n} CPU thread{'s' if n > 1 else ''} ({os.cpu_count()} cores)"


def _head_text(model_cfg) -> str:
    head = model_cfg.head_options
    if model_cfg.head == "spl":
        return f"{head.variant} SPL head ({head.hidden} units a joint)"
    return f"{model_cfg.head} head" + (f" ({head.hidden} units)" if head is not None else "")


def _verdict_lines(models, baseline) -> list[str]:
    lines = []
    what = _verdict_metric(DEMO_PROTOCOL).label.lower().replace(" ", "-")  # joint-angle
    for m in models:
        verdict = beats_baseline(m.result, baseline)
        parts = ", ".join(f"until {ms} ms {a:.3f} vs {b:.3f}" for ms, (a, b, _) in verdict.items())
        word = "beats" if all(ok for _, _, ok in verdict.values()) else "does NOT beat"
        lines.append(f"{m.label} {word} zero-velocity ({what} sum, {parts})")
    return lines


def _most_moving_window(samples: ProtocolSamples) -> int:
    """The test window whose target strays furthest from its last seed pose: where zero-velocity is
    worst, so the animation shows what the models add."""
    drift = np.abs(samples.target - samples.seed[:, -1:]).mean(axis=(1, 2, 3))  # (N,)
    return int(np.argmax(drift))


def _render_window(path: Path, models: list[DemoModel], samples: ProtocolSamples, *, window: int) -> Path:
    from posecast.viz.render import positions_from_rotations, render  # matplotlib only here

    skeleton = get_skeleton(samples.protocol.skeleton)
    major = list(skeleton.major_joints)

    def positions(expmap: np.ndarray) -> np.ndarray:
        # major joints only, as the models predict them: the root and hands stay at the rest pose
        return positions_from_rotations(expmap_to_rotmat(torch.from_numpy(expmap[:, major]).double()), skeleton)

    seed = samples.seed[window : window + 1]  # (1, Ts, J, 3)
    tracks = {}
    for m in models:
        pred = m.forecaster.predict(torch.from_numpy(seed), samples.target.shape[1])[0]  # (T, K, 3, 3)
        # projected as the metrics project it: a raw network output need not be a rotation, and its
        # forward kinematics can fly off (an untrained model's does) and shrink every panel's skeleton
        tracks[m.label] = positions_from_rotations(project_to_rotation(pred.double()), skeleton)[
            GIF_EVERY - 1 :: GIF_EVERY
        ]
    tracks["ground truth"] = positions(samples.target[window])[GIF_EVERY - 1 :: GIF_EVERY]
    # Taking the frames that end each step of GIF_EVERY keeps the last seed pose and the captions' ms exact.
    seed_positions = positions(seed[0, -GIF_SEED_FRAMES:])[GIF_EVERY - 1 :: GIF_EVERY]
    # no colours given: each model in its palette colour (posecast.viz.colors), as in the report's curves and the page
    return render(
        path,
        tracks,
        parents=skeleton.parents,
        fps=samples.protocol.fps / GIF_EVERY,
        seed=seed_positions,
        layout="side",
        up="+y",
        panel_px=300,
        joint_names=skeleton.joint_names,
    )


def _write_view(path: Path, models: list[DemoModel], samples: ProtocolSamples) -> Path:
    """report/view.html: the test windows with both models and zero-velocity, in ``posecast view``'s page."""
    from posecast.evaluation.viewer import forecasters_view_set  # here: the viewer's page code only for the page
    from posecast.viz.view import write_view

    forecasters = {m.label: m.forecaster for m in models}
    forecasters[BASELINE] = baseline_forecaster(BASELINE, skeleton=samples.scoring_skeleton(), protocol=DEMO_PROTOCOL)
    view_set = forecasters_view_set(forecasters, samples, data="synthetic test split (posecast demo)")
    return write_view(path, view_set, title=f"posecast demo · {DEMO_PROTOCOL} test windows")


def _summary(result: DemoResult, groups: dict) -> list[str]:
    """What the command prints at the end: the joint-angle sums of both layouts, the verdicts, the times."""
    short, long = (comparison_table(groups, layout=layout) for layout in ("short", "long"))
    label = _verdict_metric(DEMO_PROTOCOL).label  # the table's columns of the verdict's metric: "Joint angle 400"
    header = [short[0][0], *(h for h in short[0] + long[0] if h.startswith(label))]
    rows = [
        [a[0], *(c for h, c in zip(short[0] + long[0], a + b) if h.startswith(label))]
        for a, b in zip(short[1], long[1])
    ]
    table = render_table(header, rows)
    lines = [f"{DEMO_PROTOCOL} on {result.num_test_windows} synthetic test windows (sums until t ms):", table.rstrip()]
    lines += _verdict_lines(result.models, result.baseline)
    times = ", ".join(f"{k} {v:.0f} s" for k, v in result.seconds.items())
    lines.append(f"report: {result.report} ({times})")
    return lines


# --------------------------------------------------------------------------------------- helpers


@contextmanager
def _timed(clock: dict[str, float], name: str) -> Iterator[None]:
    start = time.perf_counter()
    try:
        yield
    finally:
        clock[name] = time.perf_counter() - start


@contextmanager
def _replacing_entries(out: Path, *, force: bool) -> Iterator[None]:
    """Give the body an ``out`` without the demo's entries; put the old ones back if the body fails.

    The old entries are moved (one rename each) into a hidden folder inside ``out``, so they are
    deleted only after the new ones are complete; other files in ``out`` are never touched.
    """
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: exists and is not a folder")
    created = not out.exists()
    if not created and any(out.iterdir()) and not force:
        raise InputError(
            f"{out}: the folder exists and is not empty; choose another --out, or pass --force "
            f"to replace its {', '.join(DEMO_ENTRIES)}"
        )
    out.mkdir(parents=True, exist_ok=True)
    previous = Path(tempfile.mkdtemp(prefix=".previous-", dir=out))
    moved = [name for name in DEMO_ENTRIES if os.path.lexists(out / name)]
    for name in moved:
        os.replace(out / name, previous / name)
    try:
        yield
    except BaseException:
        for name in DEMO_ENTRIES:
            _remove(out / name)  # the incomplete new entry
        for name in moved:
            os.replace(previous / name, out / name)
        previous.rmdir()
        if created and not any(out.iterdir()):
            out.rmdir()
        raise
    _remove(previous)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif os.path.lexists(path):
        path.unlink()
