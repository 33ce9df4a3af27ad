"""Compare runs in the paper's layouts: Table 5 (long term), Table 7 (short term), Table 6 (H3.6M).

Runs whose resolved configs (``RUN/config.yaml``) are equal but for the seed and the keys that do not
change results (:data:`NOT_RESULT_KEYS`) are seeds of one experiment: averaged and shown as mean ± the sample
standard deviation (n − 1; the captions say so), as the paper's ablation tables average several runs. Any
other runs get a row each, labelled by the keys in which they differ (``simlpe-cpu lr=0.003``); a row names
its seeds, and runs of one config that repeat a seed are counted once and marked.
Run results are written here too (:func:`save_run_result`), beside the reading of them.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from posecast.data.datasets import get_dataset
from posecast.data.frames import frames_at_ms
from posecast.errors import InputError
from posecast.evaluation.protocols import get_protocol
from posecast.evaluation.resolve import family_of, table_of
from posecast.evaluation.tables import PER_ACTION_DIGITS, csv_text, latex_text, render_table, result_key
from posecast.fileio import atomic_folder, atomic_write_text, write_json
from posecast.runs import RunFolder

__all__ = [
    "RunResult",
    "load_run",
    "save_run_result",
    "group_runs",
    "repeated_seeds",
    "STD_NOTE",
    "table_caption",
    "NOT_RESULT_KEYS",
    "SEED_KEY",
    "comparison_table",
    "until_comparison",
    "per_action_comparison",
    "mpjpe_comparison",
    "write_report",
    "LAYOUTS",
    "UNTIL_LEGEND",
    "PER_ACTION_LEGEND",
]


#: horizons (ms) of each layout.
LAYOUTS = {
    "long": (600, 800, 1000),  # Table 5
    "short": (100, 200, 300, 400),  # Table 7 and the paper's Table 2
    "h36m": (80, 160, 320, 400),  # Table 6
    "3d": (80, 160, 320, 400, 560, 720, 880, 1000),  # the 3D-joint papers: docs/protocols/mpjpe.md#horizons-and-labels
    "stochastic": (),  # K futures a window (docs/protocols/stochastic.md): one value a window, no horizons
}
#: (a protocol's table says which of them it prints: ``resolve.table_of(protocol).report_layouts``)


#: the config key that tells seeds apart
SEED_KEY = "train.seed"
#: config keys that do not change a run's numbers: runs that differ only in them (and the seed) are seeds of one config
NOT_RESULT_KEYS = ("data.store", "train.log_every", "train.num_workers", "train.device", "train.checkpoint_every")


@dataclass(frozen=True)
class RunResult:
    """One evaluated run: its label (the user's ``--label``, else the preset or the folder name), seed,
    scored result, and its resolved config as flat dotted keys (None where the run has no ``config.yaml``).
    ``named``: the label is the user's."""

    label: str
    seed: int | None
    result: dict
    path: Path
    config: Mapping[str, object] | None = None
    named: bool = False
    repeats: tuple[Path, ...] = ()  # other runs of this config and seed: counted once, as this one


def save_run_result(run_dir: str | Path, result: dict, *, preset: str, seed: int | None) -> Path:
    """Write a test result into ``RUN/eval/<protocol>.json`` (atomically; other protocols' files stay), with
    the run, preset and seed that :func:`load_run` reads back."""
    path = RunFolder(run_dir).eval(result["protocol"])
    write_json(path, {**result, "run": str(run_dir), "preset": preset, "seed": seed})
    return path


def load_run(path: str | Path, *, protocol: str | None = None, label: str | None = None) -> RunResult:
    """Read ``RUN/eval/<protocol>.json`` (or a result JSON file itself), the run's preset and seed, and its
    ``config.yaml`` (the run folder's, or that of the run a ``RUN/eval/`` file lies in). ``label``: the
    user's name of the run."""
    path = Path(path)
    if path.is_file():
        files = [path]
    elif not path.exists():
        raise InputError(f"{path}: no such run folder or result file")
    else:
        run = RunFolder(path)
        files = [file for file in run.eval_files() if protocol is None or file == run.eval(protocol)]
        if not files:
            raise InputError(
                f"{path}: no evaluation result (expected {run.eval(protocol or '<protocol>')}; "
                "run `posecast evaluate` first)"
            )
        if len(files) > 1:
            raise InputError(
                f"{path}: results for several protocols ({', '.join(f.stem for f in files)}); "
                "choose one with --protocol"
            )
    try:
        result = json.loads(files[0].read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise InputError(f"{files[0]}: invalid JSON: {err}") from None
    if not isinstance(result, dict):
        raise InputError(f"{files[0]}: not a posecast result (a JSON {type(result).__name__}, not an object)")
    _check_keys(result, (("protocol", str),), where=files[0])
    try:
        family = family_of(result["protocol"])
    except InputError as err:
        raise InputError(f"{files[0]}: {err}") from None
    _check_keys(result, (("per_frame", dict), *((key, dict) for key in family.result_keys)), where=files[0])
    _check_numbers(result, where=files[0])
    result.setdefault("fps", get_protocol(result["protocol"]).fps)  # results written before they carried it
    config = _run_config(path.parent.parent if path.is_file() and path.parent.name == "eval" else path)
    named = label is not None
    if label is None:
        label = result.get("preset") or result.get("run") or (path.stem if path.is_file() else path.name)
    seed = result.get("seed", None if config is None else config.get(SEED_KEY))
    return RunResult(label=str(label), seed=seed, result=result, path=path, config=config, named=named)


def _run_config(folder: Path) -> dict[str, object] | None:
    """The run's resolved config as ``{dotted key: value}``, or None where the folder has none."""
    file = RunFolder(folder).config
    if not file.is_file():
        return None
    try:
        config = yaml.safe_load(file.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        reason = " ".join(str(err).split())[:200]
        raise InputError(f"{file}: not a readable run config ({type(err).__name__}: {reason})") from None
    if not isinstance(config, dict):
        raise InputError(f"{file}: not a run config (a YAML {type(config).__name__}, not a mapping)")
    return _flatten(config)


def _flatten(mapping: Mapping, prefix: str = "") -> dict[str, object]:
    flat = {}
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(_flatten(value, f"{name}."))
        else:
            flat[name] = tuple(value) if isinstance(value, list) else value
    return flat


def _check_keys(result: dict, keys, *, where: Path) -> None:
    for key, kind in keys:
        if key not in result:
            raise InputError(f"{where}: not a posecast result (no {key!r})")
        if not isinstance(result[key], kind):
            raise InputError(f"{where}: not a posecast result ({key!r} is a {type(result[key]).__name__})")


def _check_numbers(result: dict, *, where: Path) -> None:
    """The numbers of a result file are numbers: a damaged file fails here, not as a nonsense table or a traceback."""

    def number(v) -> bool:
        return v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))

    def series(v) -> bool:
        return isinstance(v, list) and all(number(x) for x in v)

    for metric, values in result["per_frame"].items():
        ok = all(series(v) for v in values.values()) if isinstance(values, dict) else series(values)
        if not ok:
            raise InputError(f"{where}: per_frame.{metric} must be lists of numbers; the result file is damaged")
    for frames, values in result.get("until", {}).items():
        if not isinstance(values, dict) or not all(number(v) for v in values.values()):
            raise InputError(f"{where}: until.{frames} must map metrics to numbers; the result file is damaged")
    for key in ("n_samples", "seed"):
        if key in result and not number(result[key]):
            raise InputError(f"{where}: {key!r} must be a number, got {result[key]!r:.40}")


def group_runs(runs: list[RunResult]) -> dict[str, list[RunResult]]:
    """Runs grouped as seeds of one config, in first-seen order; all must share one protocol.

    Runs are seeds of one another where their labels' base (the preset) and their configs agree on every key
    but :data:`SEED_KEY` and :data:`NOT_RESULT_KEYS`; runs without a ``config.yaml`` (result files) group by
    label alone. Groups of one base are labelled by what sets them apart (``simlpe-cpu lr=0.003``), then by
    the seeds they hold (``(seeds 1, 2, 3)``). A seed that several runs of a group repeat is counted once: the
    group keeps the first of them, whose ``repeats`` name the others, and its label says ``[seed S ×2, counted
    once]`` (:func:`repeated_seeds` names the runs). A user's label (``RunResult.named``) is kept as it is (the
    seeds follow it); one label for runs of different configs is an error.
    """
    protocols = {r.result["protocol"] for r in runs}
    if len(protocols) > 1:
        raise InputError(
            f"runs use different protocols ({', '.join(sorted(protocols))}); compare one protocol at a time"
        )
    by_key: dict[tuple, list[RunResult]] = {}
    for run in runs:
        by_key.setdefault((run.label, _comparable(run.config)), []).append(run)
    labels = _labels(by_key)
    groups: dict[str, list[RunResult]] = {}
    for key, members in by_key.items():
        repeats = _repeats(members)
        members = _one_run_a_seed(members)
        seeds = [str(r.seed) for r in members if r.seed is not None]
        label = labels[key] + (f" (seed{'s' if len(seeds) > 1 else ''} {', '.join(seeds)})" if seeds else "")
        label += "".join(f" [seed {seed} ×{count}, counted once]" for seed, count in repeats.items())
        groups[label] = members
    return groups


def _one_run_a_seed(runs: list[RunResult]) -> list[RunResult]:
    """The first run of each seed, which keeps the paths of the others (``repeats``); runs without a seed all stay."""
    first: dict[int, int] = {}
    kept: list[RunResult] = []
    for run in runs:
        if run.seed is None or run.seed not in first:
            if run.seed is not None:
                first[run.seed] = len(kept)
            kept.append(run)
        else:
            i = first[run.seed]
            kept[i] = dataclasses.replace(kept[i], repeats=(*kept[i].repeats, run.path))
    return kept


def _comparable(config: Mapping | None) -> tuple | None:
    """The config keys that change results, as a hashable key (None: the run's config is unknown)."""
    if config is None:
        return None
    return tuple(sorted((k, repr(v)) for k, v in _results_keys(config).items()))


def _labels(by_key: dict[tuple, list[RunResult]]) -> dict[tuple, str]:
    """Each group's label: its base, then the values of the keys in which it differs from groups of that base."""
    labels = {}
    for base in dict.fromkeys(label for label, _ in by_key):
        keys = [key for key in by_key if key[0] == base]
        if len(keys) == 1:
            labels[keys[0]] = base
            continue
        configs = [_results_keys(by_key[key][0].config or {}) for key in keys]
        differing = _differing([config for key, config in zip(keys, configs) if key[1] is not None])
        if any(run.named for key in keys for run in by_key[key]):
            what = ", ".join(differing) or "a run without config.yaml"
            raise InputError(f"--label {base!r} names runs whose configs differ ({what}); give each its own label")
        short = {k: k.rsplit(".", 1)[-1] for k in differing}
        if len(set(short.values())) < len(short):  # two keys of one last name (model.rnn.hidden, …): spell them out
            short = {k: k for k in differing}
        for key, config in zip(keys, configs):
            if key[1] is None:
                parts = [f"({by_key[key][0].path.name})"]
            else:
                parts = [f"{short[k]}={_value(config.get(k, 'unset'))}" for k in differing]
            labels[key] = " ".join([base, *parts])
    return labels


def _results_keys(config: Mapping) -> dict[str, object]:
    return {k: v for k, v in config.items() if k != SEED_KEY and k not in NOT_RESULT_KEYS}


def _differing(configs: list[dict]) -> list[str]:
    """The keys whose values are not the same in all ``configs`` (a missing key counts as a value), in order."""
    keys = list(dict.fromkeys(k for config in configs for k in config))
    return [k for k in keys if len({repr(config.get(k, "<unset>")) for config in configs}) > 1]


def _value(value) -> str:
    """A config value in short form: ``0.003``, ``gru``, ``(1, 2)``."""
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _repeats(runs: list[RunResult]) -> dict[int, int]:
    """Seeds that several runs of one group share: ``{seed: number of runs}``."""
    seeds = [r.seed for r in runs if r.seed is not None]
    return {seed: seeds.count(seed) for seed in dict.fromkeys(seeds) if seeds.count(seed) > 1}


def repeated_seeds(groups: dict[str, list[RunResult]]) -> list[str]:
    """One warning line for each seed that runs of one group repeat: the same config and seed twice is a
    repeat (the same numbers, or nondeterminism), not a second seed."""
    lines = []
    for label, runs in groups.items():
        for run in runs:
            if run.repeats:
                paths = ", ".join(str(p) for p in (run.path, *run.repeats))
                lines.append(
                    f"{label}: {paths} have the same config and seed {run.seed}: a repeat, not another seed "
                    "(counted once)"
                )
    return lines


#: what a "mean ± std" cell shows, as the captions say it
STD_NOTE = "mean ± sample standard deviation (n − 1) over the seeds a row names"


def _cell(values: list[float], digits: int, numbers: bool = False):
    """``"mean ± std"`` over seeds (the mean alone for one run); with ``numbers``, ``(mean, std or None)``."""
    mean = float(np.mean(values))
    std = float(np.std(values, ddof=1)) if len(values) > 1 else None  # the sample std (STD_NOTE)
    if numbers:
        return mean, std
    if std is None:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def _until_value(result: dict, frames: int, metric: str) -> float:
    row = result["until"].get(str(frames))
    if row is None:
        raise InputError(f"result of {result.get('run', 'a run')} has no value until {frames} frames")
    return float(row[metric])


def comparison_table(
    groups: dict[str, list[RunResult]], *, layout: str, numbers: bool = False
) -> tuple[list[str], list[list]]:
    """(header, rows): AMASS: one row per group, columns metric × horizon; H3.6M/CMU and 3D: one row
    per group and action, columns the horizons. Cells are ``"mean ± std"`` strings over seeds, or
    with ``numbers`` ``(mean, std or None)`` pairs (the label columns stay strings)."""
    if layout not in LAYOUTS:
        raise InputError(f"unknown layout {layout!r}; expected one of {', '.join(LAYOUTS)}")
    first = next(iter(groups.values()))[0].result
    protocol = get_protocol(first["protocol"])
    table = table_of(protocol)
    if layout not in table.report_layouts:
        raise InputError(
            f"layout {layout!r} does not fit protocol {protocol.name}; use {' or '.join(table.report_layouts)}"
        )
    return table.compare(groups, LAYOUTS[layout], protocol, numbers)


def per_action_comparison(
    groups: dict[str, list[RunResult]], ms: tuple[int, ...], protocol, numbers: bool = False
) -> tuple[list[str], list[list]]:
    """Rows (model, action) × the horizons: the per-frame Euler error, mean ± std over seeds."""
    first = next(iter(groups.values()))[0].result
    frames = [frames_at_ms(m, protocol.fps) for m in ms]
    # protocol: docs/protocols/rotation.md#cmu-euler-8 — CMU prints H3.6M's labels at 60 Hz frames: take the
    # protocol's own frame of each label
    labels = dict(zip(protocol.report_ms, protocol.report_frames))
    frames = [labels[m] + 1 if m in labels else f for m, f in zip(ms, frames)]
    # only actions every run scored: a run that skipped an action (missing files) has no value for it
    actions = [
        a for a in first["srnn_euler"] if all(a in r.result["srnn_euler"] for runs in groups.values() for r in runs)
    ]
    _check_common(actions, groups)
    header = ["model", "action", *(str(m) for m in ms)]
    rows = []
    for label, runs in groups.items():
        # protocol: docs/protocols/rotation.md#h36m-srnn — H3.6M numbers are per frame: target frame f is index f − 1.
        values = np.array([[[r.result["srnn_euler"][a][f - 1] for f in frames] for a in actions] for r in runs])
        digits = PER_ACTION_DIGITS
        for i, a in enumerate(actions):
            rows.append([label, a, *(_cell(values[:, i, j].tolist(), digits, numbers) for j in range(len(frames)))])
        # the mean over actions (of those every run scored) of each run, then mean ± std over seeds
        average = values.mean(axis=1)
        rows.append([label, "average", *(_cell(average[:, j].tolist(), digits, numbers) for j in range(len(frames)))])
    return header, rows


def until_comparison(
    groups: dict[str, list[RunResult]], ms: tuple[int, ...], protocol, numbers: bool = False
) -> tuple[list[str], list[list]]:
    """One row per group, columns (tabled metric of the family) × horizon: the values until t, mean ± std over seeds."""
    frames = [frames_at_ms(m, protocol.fps) for m in ms]
    metrics = family_of(protocol).tabled()
    header = ["model", *(f"{metric.label} {m}" for metric in metrics for m in ms)]
    rows = []
    for label, runs in groups.items():
        cells = []
        for metric in metrics:
            values = ([_until_value(r.result, f, metric.column) for r in runs] for f in frames)
            cells += [_cell(v, metric.digits, numbers) for v in values]
        rows.append([label, *cells])
    return header, rows


def mpjpe_comparison(
    groups: dict[str, list[RunResult]], ms: tuple[int, ...], protocol, numbers: bool = False
) -> tuple[list[str], list[list]]:
    """Rows (model, action) and (model, average) × the horizons of each tabled metric of the family (MPJPE in
    mm), mean ± std over seeds; with more than one such metric, a column after the model names it."""
    first = next(iter(groups.values()))[0].result
    actions = [a for a in first["actions"] if all(a in r.result["actions"] for runs in groups.values() for r in runs)]
    _check_common(actions, groups)
    labels = dict(zip(protocol.report_ms, protocol.report_frames))
    frames = [labels[m] for m in ms if m in labels]
    metrics = family_of(protocol).tabled()
    named = len(metrics) > 1
    header = ["model", *(["metric"] if named else []), "action", *(str(m) for m in ms if m in labels)]
    rows = []
    for label, runs in groups.items():
        for metric in metrics:
            key, digits, lead = result_key(metric, protocol), metric.digits, [label, *([metric.label] if named else [])]
            for action in actions:
                cells = (_cell([r.result["actions"][action][key][f] for r in runs], digits, numbers) for f in frames)
                rows.append([*lead, action, *cells])
            # protocol: docs/protocols/mpjpe.md#mpjpe — the average row is the mean over actions (of those every
            # run scored).
            average = [
                [float(np.mean([r.result["actions"][a][key][f] for a in actions])) for f in frames] for r in runs
            ]
            rows.append(
                [*lead, "average", *(_cell([v[i] for v in average], digits, numbers) for i in range(len(frames)))]
            )
    return header, rows


def table_caption(protocol: str, header: list[str], rows: list[list]) -> str:
    """What a comparison table's values are (metric, unit, joints: the protocol's table title) and, for a
    per-action table, how many of the benchmark's actions (its dataset entry's ``actions``) its average covers,
    naming the skipped ones: ``MPJPE (mm, all 32 joints) per action; the average covers 11 of 15 actions
    (skipped: …)``."""
    proto = get_protocol(protocol)
    table = table_of(proto)
    if table.caption is not None:  # a table that says itself what its values are (the stochastic tables)
        return table.caption(proto, header, rows)
    caption = table.title(proto)
    if any(" ± " in cell for row in rows for cell in row if isinstance(cell, str)):
        caption += f"; {STD_NOTE}"
    if "action" not in header:
        return caption
    column = header.index("action")
    covered = list(dict.fromkeys(row[column] for row in rows if row[column] != "average"))
    benchmark = get_dataset(proto.dataset).actions
    if not benchmark:
        return f"{caption}; the average covers {len(covered)} actions"
    skipped = [a for a in benchmark if a not in covered]
    caption += f"; the average covers {len(covered)} of {len(benchmark)} actions"
    return caption + (f" (skipped: {', '.join(skipped)})" if skipped else "")


def _check_common(actions: list[str], groups: dict[str, list[RunResult]]) -> None:
    if not actions:
        paths = ", ".join(str(r.path) for runs in groups.values() for r in runs)
        raise InputError(f"{paths}: the runs scored no action in common; nothing to compare or average")


def write_report(
    out: Path,
    groups: dict[str, list[RunResult]],
    tables: dict[str, tuple[list[str], list[list[str]]]],
    *,
    protocol: str,
    title: str | None = None,
    intro: Sequence[str] = (),
    appendix: Sequence[str] = (),
) -> Path:
    """Write ``report.md`` (the tables and curves), ``report-<layout>.csv`` / ``.tex``, ``pck.png`` (rotation
    protocols) and ``errors.png``. The CSV files hold numbers: a ``mean`` and a ``std`` column (over
    seeds; empty for a single run) for each value of the tables, under a ``# caption`` line; every
    table carries its :func:`table_caption` (the Markdown line above it, the LaTeX ``\\caption``).

    ``tables``: ``{layout: comparison_table(...)}``. ``intro`` and ``appendix`` are Markdown lines put
    under the title and after the figures (``posecast demo`` says there what it trained). The files are
    written whole or not at all (``fileio.atomic_folder``: a full disk leaves ``out`` as it was).
    """
    with atomic_folder(out) as folder:
        _write_report_files(folder, groups, tables, protocol=protocol, title=title, intro=intro, appendix=appendix)
    return Path(out) / "report.md"


def _write_report_files(out: Path, groups, tables, *, protocol: str, title, intro, appendix) -> None:
    from posecast.viz.plots import plot_error_curves, plot_pck, save_figure  # matplotlib only when writing

    markdown = [title or f"# posecast report · {protocol}", ""]
    if intro:
        markdown += [*intro, ""]
    proto, family = get_protocol(protocol), family_of(protocol)
    markdown += [*family.legend(table_of(proto)), ""]
    for layout, (header, rows) in tables.items():
        heading = f"## {layout} term" if layout in ("short", "long") else f"## {table_of(proto).heading}"
        caption = table_caption(protocol, header, rows)
        markdown += [heading, "", f"{caption}.", "", render_table(header, rows, style="markdown")]
        csv = _csv(*comparison_table(groups, layout=layout, numbers=True))
        atomic_write_text(out / f"report-{layout}.csv", f"# {caption}\n{csv}")
        atomic_write_text(out / f"report-{layout}.tex", _latex(caption, render_table(header, rows, style="latex")))
    results = {label: _mean_curves(runs) for label, runs in groups.items()}  # the curves of the tables' means
    if family.pck:
        save_figure(plot_pck(results), out / "pck.png")
        markdown += ["![PCK curves](pck.png)", ""]
    save_figure(plot_error_curves(results, metrics=family.curves), out / "errors.png")
    markdown += ["![error versus horizon](errors.png)", ""]
    if any(len(runs) > 1 for runs in groups.values()):
        markdown += ["The curves of a row of several seeds are the mean over its seeds.", ""]
    if appendix:
        markdown += [*appendix, ""]
    atomic_write_text(out / "report.md", "\n".join(markdown))


def _mean_curves(runs: list[RunResult]) -> dict:
    """The first run's result with its per-frame curves replaced by the mean over ``runs`` (the seeds of a row,
    as the table averages them); curves of different lengths are not averaged (the first run's stay)."""
    first = runs[0].result
    if len(runs) == 1:
        return first

    def mean(values: list):
        if all(isinstance(v, dict) for v in values):
            keys = values[0].keys()
            if all(v.keys() == keys for v in values):
                return {k: mean([v[k] for v in values]) for k in keys}
            return values[0]
        try:
            return np.mean(np.asarray(values, dtype=np.float64), axis=0).tolist()
        except ValueError:  # ragged: another number of frames
            return values[0]

    return {**first, "per_frame": mean([r.result["per_frame"] for r in runs])}


def _latex(caption: str, tabular: str) -> str:
    """The tabular in a table with the caption (what the values are, which actions the average covers)."""
    text = latex_text(caption)
    return "\n".join([r"\begin{table}", r"\centering", rf"\caption{{{text}}}", tabular.rstrip(), r"\end{table}"]) + "\n"


def _csv(header: list[str], rows: list[list]) -> str:
    """CSV of a ``numbers=True`` table: each (mean, std) cell becomes a ``mean`` and a ``std`` column."""
    values = [i for i, cell in enumerate(rows[0]) if isinstance(cell, tuple)] if rows else []
    names = [
        part for i, name in enumerate(header) for part in ((f"{name} mean", f"{name} std") if i in values else (name,))
    ]
    lines = [names]
    for row in rows:
        cells = []
        for cell in row:
            if isinstance(cell, tuple):
                cells += [repr(cell[0]), "" if cell[1] is None else repr(cell[1])]
            else:
                cells.append(str(cell))
        lines.append(cells)
    return csv_text(lines)  # quoted where a label holds a comma, a quote or a line break


#: how to read the tables of the "until" layout (AMASS); a line for each metric follows (``Metric.legend``)
UNTIL_LEGEND = (
    "How to read the tables (see docs/protocols/rotation.md): every value is a **sum** of per-frame errors over "
    "the predicted frames until t ms (not a mean), so it grows with t; **lower is better**, except PCK.",
)
#: how to read the tables of the "per_action" layout (H3.6M, CMU)
PER_ACTION_LEGEND = (
    "How to read the tables (see docs/protocols/rotation.md): Martinez et al.'s Euler-angle error in "
    "radians (the L2 norm over every Euler angle of the local joint rotations whose ground truth varies) "
    "**at** each horizon (one frame, not a sum), mean over the windows of an action; **lower is better**.",
)
