"""``posecast report``: compare evaluated runs in the paper's layout (Markdown, CSV, LaTeX, PCK curves)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from posecast.errors import InputError
from posecast.evaluation.report import (
    LAYOUTS,
    NOT_RESULT_KEYS,
    SEED_KEY,
    comparison_table,
    group_runs,
    load_run,
    repeated_seeds,
    table_caption,
    write_report,
)
from posecast.evaluation.resolve import table_of
from posecast.evaluation.tables import render_table


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report",
        help="compare runs in the paper's layout",
        description="Compare runs (folders with eval/<protocol>.json, or result JSON files). Runs whose "
        f"config.yaml files agree but for {SEED_KEY} (and {', '.join(NOT_RESULT_KEYS)}, which do not change "
        "results) are seeds of one row (mean ± sample standard deviation); other runs get a row each, labelled by "
        "the keys that differ (lr=0.003), then by their seeds (seeds 1, 2); runs of one config with the same seed "
        "count once and are marked [seed S ×2, counted once]. Layouts: long = Table 5 "
        "(600/800/1000 ms), short = Table 7 (100–400 ms), h36m = Table 6 (per action, 80–400 ms), 3d = the "
        "3D-joint papers' MPJPE per action and their average at 80–1000 ms.",
    )
    p.add_argument("runs", nargs="+", metavar="RUN")
    p.add_argument("--protocol", default=None, help="which eval/<protocol>.json to read when a run has several")
    p.add_argument(
        "--label",
        action="append",
        default=[],
        metavar="RUN=NAME",
        help="name the row of RUN (as given on the command line); repeatable",
    )
    p.add_argument(
        "--layout",
        choices=sorted(LAYOUTS),
        default=None,
        help="default: the protocol's (h36m for H3.6M/CMU Euler, 3d for MPJPE, else long and short)",
    )
    p.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="write report.md, report-<layout>.csv (mean and std columns) "
        "and report-<layout>.tex for each layout, pck.png (rotation protocols) and errors.png here",
    )
    p.set_defaults(func=run)


def _labels(items: list[str], runs: list[str]) -> dict[str, str]:
    """``--label RUN=NAME`` options → ``{RUN: NAME}``; RUN must be one of the runs given."""
    labels = {}
    for item in items:
        run, sep, name = item.partition("=")
        if not sep or not name.strip():
            raise InputError(f"--label {item!r}: expected RUN=NAME")
        matches = [r for r in runs if r == run or Path(r) == Path(run)]
        if not matches:
            raise InputError(f"--label {item!r}: {run} is not one of the runs given ({', '.join(runs)})")
        labels[matches[0]] = name.strip()
    return labels


def run(args: argparse.Namespace) -> int:
    labels = _labels(args.label, args.runs)
    groups = group_runs([load_run(path, protocol=args.protocol, label=labels.get(path)) for path in args.runs])
    for line in repeated_seeds(groups):
        print(f"posecast report: warning: {line}", file=sys.stderr)
    protocol = next(iter(groups.values()))[0].result["protocol"]
    layouts = [args.layout] if args.layout else list(table_of(protocol).report_layouts)
    tables = {layout: comparison_table(groups, layout=layout) for layout in layouts}
    for layout, table in tables.items():
        print(f"{protocol} · {layout} term" if layout in ("short", "long") else protocol)
        print(table_caption(protocol, *table))
        print(render_table(*table))
    if args.out:
        print(f"wrote {write_report(Path(args.out), groups, tables, protocol=protocol)}")
    return 0
