"""``posecast report``: compare evaluated runs in the paper's layout (Markdown, CSV, LaTeX, PCK curves)."""

from __future__ import annotations

import argparse
from pathlib import Path

from posecast.evaluation.protocols import get_protocol
from posecast.evaluation.report import LAYOUTS, comparison_table, group_runs, load_run, write_report
from posecast.evaluation.tables import render_table


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report",
        help="compare runs in the paper's layout",
        description="Compare runs (folders with eval/<protocol>.json, or result JSON files). Runs of the same preset "
        "with different seeds are averaged (mean ± std). Layouts: long = Table 5 (600/800/1000 ms), "
        "short = Table 7 (100–400 ms), h36m = Table 6 (per action, 80–400 ms), 3d = the 3D-joint papers' MPJPE "
        "per action and their average at 80–1000 ms.",
    )
    p.add_argument("runs", nargs="+", metavar="RUN")
    p.add_argument("--protocol", default=None, help="which eval/<protocol>.json to read when a run has several")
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


def run(args: argparse.Namespace) -> int:
    groups = group_runs([load_run(path, protocol=args.protocol) for path in args.runs])
    protocol = next(iter(groups.values()))[0].result["protocol"]
    layouts = [args.layout] if args.layout else list(get_protocol(protocol).table.report_layouts)
    tables = {layout: comparison_table(groups, layout=layout) for layout in layouts}
    for layout, table in tables.items():
        print(f"{protocol} · {layout} term" if layout in ("short", "long") else protocol)
        print(render_table(*table))
    if args.out:
        print(f"wrote {write_report(Path(args.out), groups, tables, protocol=protocol)}")
    return 0
