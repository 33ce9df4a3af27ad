"""Whatever a row's label holds (a line break, ``|``, ``%``, ``&``, ``#``, ``"``, ``,``, 300 characters), each format
of ``posecast report`` keeps its table whole: Markdown, LaTeX and CSV escape it their own way, and the figures
keep it legible."""

from __future__ import annotations

import csv
import itertools
import json
import re

import pytest
import roma
import torch

from posecast.cli import main
from posecast.evaluation import score
from posecast.evaluation.tables import latex_text, markdown_cell, render_table

#: labels that broke a format before it escaped them
LABELS = {
    "newline": "two\nlines",
    "pipe": "a | b",
    "percent": "drop 5%",
    "ampersand": "R&D",
    "hash": "run #2",
    "quote": 'the "big" one',
    "comma": "lr=0.1, seed 3",
    "backslash": r"C:\runs",
    "long": "a label longer than a file name " + "x" * 300,
}


def _result(tmp_path, seed: int = 0):
    gen = torch.Generator().manual_seed(seed)
    target = roma.random_rotmat((2, 60, 15), dtype=torch.float64)
    pred = target @ roma.rotvec_to_rotmat(0.1 * torch.randn(2, 60, 15, 3, generator=gen, dtype=torch.float64))
    result = score(pred.flatten(-3).numpy(), target.flatten(-3).numpy(), protocol="amass-spl", rep="rotmat")
    path = tmp_path / f"r{seed}.json"
    path.write_text(json.dumps({**result, "preset": "amass/rnn", "seed": seed}))
    return path


def _cells(line: str, separator: str) -> list[str]:
    """The cells of a row split at the separators no backslash escapes."""
    return re.split(rf"(?<!\\){re.escape(separator)}", line)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """One report of a run a label of :data:`LABELS` (seeds 0, 1, …), in that order."""
    root = tmp_path_factory.mktemp("labels")
    runs = [_result(root, seed) for seed in range(len(LABELS))]
    labels = [item for run, label in zip(runs, LABELS.values()) for item in ("--label", f"{run}={label}")]
    assert main(["report", *map(str, runs), *labels, "--out", str(root / "report")]) == 0
    return root / "report"


def _block(lines: list[str], start: int, prefix: str) -> list[str]:
    return list(itertools.takewhile(lambda line: line.startswith(prefix), lines[start:]))


def test_markdown_rows_keep_their_cells(report):
    md = (report / "report.md").read_text().splitlines()
    starts = [i for i, line in enumerate(md) if line.startswith("|") and not md[i - 1].startswith("|")]
    assert len(starts) == 2  # the short and the long table
    for start in starts:
        header, _, *rows = _block(md, start, "|")
        assert len(rows) == len(LABELS), rows  # one line a row: no label broke its row
        for seed, (row, label) in enumerate(zip(rows, LABELS.values())):
            cells = _cells(row, "|")
            assert len(cells) == len(_cells(header, "|")), row
            assert cells[1].strip() == markdown_cell(f"{label} (seed {seed})")


def test_latex_rows_keep_their_columns_and_escape_the_specials(report):
    tex = (report / "report-long.tex").read_text().splitlines()
    header = next(line for line in tex if line.startswith("model"))
    rows = tex[tex.index(r"\midrule") + 1 : tex.index(r"\bottomrule")]
    assert len(rows) == len(LABELS)  # one line a row
    for row in rows:
        assert row.endswith(r"\\") and len(_cells(row, "&")) == len(_cells(header, "&")), row
        assert not re.search(r"(?<!\\)[%#]", row), row  # an unescaped % comments out the rest, # is a parameter


def test_csv_reads_back_every_label_as_given(report):
    text = (report / "report-long.csv").read_text().split("\n", 1)[1]  # below the "# caption" line
    header, *rows = csv.reader(text.splitlines(keepends=True))
    assert [row[0] for row in rows] == [f"{label} (seed {i})" for i, label in enumerate(LABELS.values())]
    assert all(len(row) == len(header) for row in rows)


def test_the_figure_legend_stays_inside_the_figure_and_off_the_curves(tmp_path):
    from posecast.evaluation.report import load_run
    from posecast.viz.plots import plot_error_curves

    result = load_run(_result(tmp_path)).result
    fig = plot_error_curves({LABELS["long"]: result, "plain": result}, dpi=50)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    (legend,) = fig.legends
    box, page = legend.get_window_extent(renderer), fig.bbox
    assert page.x0 <= box.x0 and box.x1 <= page.x1 and page.y0 <= box.y0 and box.y1 <= page.y1
    assert not any(box.overlaps(ax.get_window_extent(renderer)) for ax in fig.axes)
    longest = max(len(line) for text in legend.get_texts() for line in text.get_text().splitlines())
    assert longest <= 40  # wrapped


@pytest.mark.parametrize(
    ("text", "markdown", "latex"),
    [
        ("a|b", r"a\|b", "a|b"),
        ("x_1 & 5% #2", "x_1 & 5% #2", r"x\_1 \& 5\% \#2"),
        ("two\nlines", "two lines", "two lines"),
        ("{$~^}", "{$~^}", r"\{\$\textasciitilde{}\textasciicircum{}\}"),
        ("1.0 ± 0.1", "1.0 ± 0.1", r"1.0 $\pm$ 0.1"),
    ],
)
def test_each_format_escapes_its_own_specials(text, markdown, latex):
    assert markdown_cell(text) == markdown and latex_text(text) == latex
    assert list(csv.reader(render_table(["model"], [[text]], style="csv").splitlines(keepends=True)))[1] == [text]
