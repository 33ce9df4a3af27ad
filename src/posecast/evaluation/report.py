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
from posecast.evaluation.tables import render_table
from posecast.fileio import atomic_write_text

__all__ = ["RunResult", "load_run", "group_runs", "comparison_table", "write_report", "LAYOUTS"]

METRICS = (("euler", "Euler"), ("joint_angle", "Joint angle"), ("positional", "Positional"), ("auc", "PCK (AUC)"))

#: horizons (ms) of each layout.
LAYOUTS = {
    "long": (600, 800, 1000),  # Table 5
    "short": (100, 200, 300, 400),  # Table 7 and the paper's Table 2
    "h36m": (80, 160, 320, 400),  # Table 6
}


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
    else:
        folder = path / "eval"
        files = sorted(folder.glob(f"{protocol}.json" if protocol else "*.json")) if folder.is_dir() else []
        if not files:
            raise InputError(f"{path}: no evaluation result (expected {folder}/{protocol or '<protocol>'}.json; run `posecast evaluate` first)")
        if len(files) > 1:
            raise InputError(f"{path}: results for several protocols ({', '.join(f.stem for f in files)}); choose one with --protocol")
    try:
        result = json.loads(files[0].read_text())
    except json.JSONDecodeError as err:
        raise InputError(f"{files[0]}: invalid JSON: {err}") from None
    for key in ("protocol", "per_frame", "until"):
        if key not in result:
            raise InputError(f"{files[0]}: not a posecast result (no {key!r})")
    label = result.get("preset") or result.get("run") or (path.stem if path.is_file() else path.name)
    return RunResult(label=str(label), seed=result.get("seed"), result=result, path=path)


def group_runs(runs: list[RunResult]) -> dict[str, list[RunResult]]:
    """Runs grouped by label, in first-seen order; all must share one protocol."""
    protocols = {r.result["protocol"] for r in runs}
    if len(protocols) > 1:
        raise InputError(f"runs use different protocols ({', '.join(sorted(protocols))}); compare one protocol at a time")
    groups: dict[str, list[RunResult]] = {}
    for run in runs:
        groups.setdefault(run.label, []).append(run)
    return groups


def _cell(values: list[float], digits: int) -> str:
    mean = float(np.mean(values))
    if len(values) == 1:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {float(np.std(values)):.{digits}f}"


def _until_value(result: dict, frames: int, metric: str) -> float:
    row = result["until"].get(str(frames))
    if row is None:
        raise InputError(f"result of {result.get('run', 'a run')} has no value until {frames} frames")
    return float(row[metric])


def comparison_table(groups: dict[str, list[RunResult]], *, layout: str) -> tuple[list[str], list[list[str]]]:
    """(header, rows): one row per group; columns metric × horizon (AMASS) or action × horizon (H3.6M)."""
    if layout not in LAYOUTS:
        raise InputError(f"unknown layout {layout!r}; expected one of {', '.join(LAYOUTS)}")
    first = next(iter(groups.values()))[0].result
    protocol = get_protocol(first["protocol"])
    if (layout == "h36m") != protocol.is_h36m:
        raise InputError(f"layout {layout!r} does not fit protocol {protocol.name}; use " + ("h36m" if protocol.is_h36m else "short or long"))
    ms = LAYOUTS[layout]
    frames = [round(m * protocol.fps / 1000) for m in ms]
    if protocol.is_h36m:
        # only actions every run scored: a run that skipped an action (missing files) has no value for it
        actions = [a for a in first["srnn_euler"] if all(a in r.result["srnn_euler"] for runs in groups.values() for r in runs)]
        header = ["model", *(f"{a} {m}" for a in actions for m in ms)]
        rows = []
        for label, runs in groups.items():
            # protocol: SPEC §5 — H3.6M numbers are per frame: target frame f is index f − 1.
            cells = [_cell([r.result["srnn_euler"][a][f - 1] for r in runs], 3) for a in actions for f in frames]
            rows.append([label, *cells])
        return header, rows
    header = ["model", *(f"{name} {m}" for _, name in METRICS for m in ms)]
    rows = []
    for label, runs in groups.items():
        cells = []
        for metric, _ in METRICS:
            digits = 2 if metric in ("euler", "auc") else 3
            cells += [_cell([_until_value(r.result, f, metric) for r in runs], digits) for f in frames]
        rows.append([label, *cells])
    return header, rows


def write_report(out: Path, groups: dict[str, list[RunResult]], tables: dict[str, tuple[list[str], list[list[str]]]], *,
                 protocol: str, title: str | None = None, intro: Sequence[str] = (),
                 appendix: Sequence[str] = ()) -> Path:  # fmt: skip
    """Write ``report.md`` (the tables and curves), ``report-<layout>.csv`` / ``.tex``, ``pck.png`` and ``errors.png``.

    ``tables``: ``{layout: comparison_table(...)}``. ``intro`` and ``appendix`` are Markdown lines put
    under the title and after the figures (``posecast demo`` says there what it trained).
    """
    from posecast.viz.plots import plot_error_curves, plot_pck, save_figure  # matplotlib only when writing

    out = Path(out)
    markdown = [title or f"# posecast report · {protocol}", ""]
    if intro:
        markdown += [*intro, ""]
    for layout, (header, rows) in tables.items():
        markdown += [f"## {layout} term" if layout != "h36m" else "## per action", "", render_table(header, rows, style="markdown")]
        atomic_write_text(out / f"report-{layout}.csv", render_table(header, rows, style="csv"))
        atomic_write_text(out / f"report-{layout}.tex", render_table(header, rows, style="latex"))
    results = {label: runs[0].result for label, runs in groups.items()}  # curves: the first seed of each
    save_figure(plot_pck(results), out / "pck.png")
    save_figure(plot_error_curves(results), out / "errors.png")
    markdown += ["![PCK curves](pck.png)", "", "![error versus horizon](errors.png)", ""]
    if appendix:
        markdown += [*appendix, ""]
    atomic_write_text(out / "report.md", "\n".join(markdown))
    return out / "report.md"
