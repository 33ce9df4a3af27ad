"""Compare runs in the paper's layouts: Table 5 (long term), Table 7 (short term), Table 6 (H3.6M).

Runs of the same preset with different seeds are averaged and shown as mean ± std, as the
paper's ablation tables average several runs.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from posecast.errors import InputError
from posecast.evaluation.protocols import get_protocol
from posecast.evaluation.tables import UNTIL_METRICS, render_table
from posecast.fileio import atomic_write_text
from posecast.runs import RunFolder

__all__ = [
    "RunResult",
    "load_run",
    "group_runs",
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
    "3d": (80, 160, 320, 400, 560, 720, 880, 1000),  # the 3D-joint papers (SPEC §7, §9): MPJPE per action
}
#: (a protocol's table says which of them it prints: ``Protocol.table.report_layouts``)


@dataclass(frozen=True)
class RunResult:
    """One evaluated run: its label (the preset, or the folder name), seed and scored result."""

    label: str
    seed: int | None
    result: dict
    path: Path


def load_run(path: str | Path, *, protocol: str | None = None) -> RunResult:
    """Read ``RUN/eval/<protocol>.json`` (or a result JSON file itself) and the run's preset and seed."""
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
        family = get_protocol(result["protocol"]).family
    except InputError as err:
        raise InputError(f"{files[0]}: {err}") from None
    _check_keys(result, (("per_frame", dict), *((key, dict) for key in family.result_keys)), where=files[0])
    _check_numbers(result, where=files[0])
    result.setdefault("fps", get_protocol(result["protocol"]).fps)  # results written before they carried it
    label = result.get("preset") or result.get("run") or (path.stem if path.is_file() else path.name)
    return RunResult(label=str(label), seed=result.get("seed"), result=result, path=path)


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
    """Runs grouped by label, in first-seen order; all must share one protocol."""
    protocols = {r.result["protocol"] for r in runs}
    if len(protocols) > 1:
        raise InputError(
            f"runs use different protocols ({', '.join(sorted(protocols))}); compare one protocol at a time"
        )
    groups: dict[str, list[RunResult]] = {}
    for run in runs:
        groups.setdefault(run.label, []).append(run)
    return groups


def _cell(values: list[float], digits: int, numbers: bool = False):
    """``"mean ± std"`` over seeds (the mean alone for one run); with ``numbers``, ``(mean, std or None)``."""
    mean = float(np.mean(values))
    if numbers:
        return mean, (float(np.std(values)) if len(values) > 1 else None)
    if len(values) == 1:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {float(np.std(values)):.{digits}f}"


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
    table = protocol.table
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
    frames = [round(m * protocol.fps / 1000) for m in ms]
    # protocol: SPEC §9 — CMU prints H3.6M's labels at 60 Hz frames: take the protocol's own frame of each label
    labels = dict(zip(protocol.report_ms, protocol.report_frames))
    frames = [labels[m] + 1 if m in labels else f for m, f in zip(ms, frames)]
    # only actions every run scored: a run that skipped an action (missing files) has no value for it
    actions = [
        a for a in first["srnn_euler"] if all(a in r.result["srnn_euler"] for runs in groups.values() for r in runs)
    ]
    header = ["model", "action", *(str(m) for m in ms)]
    rows = []
    for label, runs in groups.items():
        for a in actions:
            # protocol: SPEC §5 — H3.6M numbers are per frame: target frame f is index f − 1.
            rows.append(
                [label, a, *(_cell([r.result["srnn_euler"][a][f - 1] for r in runs], 3, numbers) for f in frames)]
            )
    return header, rows


def until_comparison(
    groups: dict[str, list[RunResult]], ms: tuple[int, ...], protocol, numbers: bool = False
) -> tuple[list[str], list[list]]:
    """One row per group, columns metric × horizon: the values until t, mean ± std over seeds."""
    frames = [round(m * protocol.fps / 1000) for m in ms]
    header = ["model", *(f"{name} {m}" for name, _ in UNTIL_METRICS.values() for m in ms)]
    rows = []
    for label, runs in groups.items():
        cells = []
        for metric, (_, digits) in UNTIL_METRICS.items():
            cells += [_cell([_until_value(r.result, f, metric) for r in runs], digits, numbers) for f in frames]
        rows.append([label, *cells])
    return header, rows


def mpjpe_comparison(
    groups: dict[str, list[RunResult]], ms: tuple[int, ...], protocol, numbers: bool = False
) -> tuple[list[str], list[list]]:
    """Rows (model, action) and (model, average) × the horizons: MPJPE in mm, mean ± std over seeds."""
    first = next(iter(groups.values()))[0].result
    actions = [a for a in first["actions"] if all(a in r.result["actions"] for runs in groups.values() for r in runs)]
    labels = dict(zip(protocol.report_ms, protocol.report_frames))
    frames = [labels[m] for m in ms if m in labels]
    header = ["model", "action", *(str(m) for m in ms if m in labels)]
    rows = []
    for label, runs in groups.items():
        for action in actions:
            rows.append(
                [
                    label,
                    action,
                    *(_cell([r.result["actions"][action]["mpjpe"][f] for r in runs], 1, numbers) for f in frames),
                ]
            )
        # protocol: SPEC §7 — the average row is the mean over actions (of those every run scored).
        average = [
            [float(np.mean([r.result["actions"][a]["mpjpe"][f] for a in actions])) for f in frames] for r in runs
        ]
        rows.append([label, "average", *(_cell([v[i] for v in average], 1, numbers) for i in range(len(frames)))])
    return header, rows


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
    seeds; empty for a single run) for each value of the tables.

    ``tables``: ``{layout: comparison_table(...)}``. ``intro`` and ``appendix`` are Markdown lines put
    under the title and after the figures (``posecast demo`` says there what it trained).
    """
    from posecast.viz.plots import plot_error_curves, plot_pck, save_figure  # matplotlib only when writing

    out = Path(out)
    markdown = [title or f"# posecast report · {protocol}", ""]
    if intro:
        markdown += [*intro, ""]
    proto = get_protocol(protocol)
    markdown += [*proto.table.legend, ""]
    for layout, (header, rows) in tables.items():
        heading = f"## {layout} term" if layout in ("short", "long") else "## per action"
        markdown += [heading, "", render_table(header, rows, style="markdown")]
        atomic_write_text(out / f"report-{layout}.csv", _csv(*comparison_table(groups, layout=layout, numbers=True)))
        atomic_write_text(out / f"report-{layout}.tex", render_table(header, rows, style="latex"))
    results = {label: runs[0].result for label, runs in groups.items()}  # curves: the first seed of each
    if proto.family.pck:
        save_figure(plot_pck(results), out / "pck.png")
        markdown += ["![PCK curves](pck.png)", ""]
    save_figure(plot_error_curves(results, metrics=proto.family.curves), out / "errors.png")
    markdown += ["![error versus horizon](errors.png)", ""]
    if appendix:
        markdown += [*appendix, ""]
    atomic_write_text(out / "report.md", "\n".join(markdown))
    return out / "report.md"


def _csv(header: list[str], rows: list[list]) -> str:
    """CSV of a ``numbers=True`` table: each (mean, std) cell becomes a ``mean`` and a ``std`` column."""
    values = [i for i, cell in enumerate(rows[0]) if isinstance(cell, tuple)] if rows else []
    names = [
        part for i, name in enumerate(header) for part in ((f"{name} mean", f"{name} std") if i in values else (name,))
    ]
    lines = [",".join(names)]
    for row in rows:
        cells = []
        for cell in row:
            if isinstance(cell, tuple):
                cells += [repr(cell[0]), "" if cell[1] is None else repr(cell[1])]
            else:
                cells.append(str(cell))
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


#: how to read the tables of the "until" layout (AMASS)
UNTIL_LEGEND = (
    "How to read the tables (SPEC §4): every value is a **sum** of per-frame errors over the predicted frames "
    "until t ms (not a mean), so it grows with t; **lower is better**, except PCK.",
    "",
    "- **Euler**: Martinez et al.'s Euler-angle error, radians: the L2 norm over every Euler angle of the "
    "local joint rotations whose ground truth varies.",
    "- **Joint angle**: the angle of the rotation between predicted and true global joint rotations, radians, "
    "mean over the major joints.",
    "- **Positional**: the distance between predicted and true joint positions after forward kinematics, in "
    "thigh units (one thigh bone long), mean over the major joints.",
    "- **PCK (AUC)**: the share of joints closer than ρ to the truth, as the area under that curve over "
    "ρ = 0.001–0.3 thigh units, between 0 and 1; the mean (not a sum) over the frames; **higher is better**.",
)
#: how to read the tables of the "per_action" layout (H3.6M, CMU)
PER_ACTION_LEGEND = (
    "How to read the tables (SPEC §5): Martinez et al.'s Euler-angle error in radians (the L2 norm over every "
    "Euler angle of the local joint rotations whose ground truth varies) **at** each horizon (one frame, not "
    "a sum), mean over the windows of an action; **lower is better**.",
)
