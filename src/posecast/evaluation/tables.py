"""Result tables in the paper's layout, as plain text, Markdown, CSV or LaTeX.

The protocol's table (``resolve.table_of(protocol)``, its metric family's table of ``Protocol.layout``)
decides; the rows of each are built here, over the family's tabled metrics: ``until`` (AMASS, Tables 5
and 7): one row per metric, one column per horizon in ms, values "until t"; ``per_action`` (H3.6M
Table 6, CMU): one row per action, the per-frame Euler error at 80…1000 ms; ``mpjpe`` (3D protocols): one
row per action and their average, MPJPE in mm at the protocol's horizons (a block per tabled metric).
"""

from __future__ import annotations

import csv
import io

from posecast.data.frames import ms_at_frame
from posecast.evaluation.protocols import Protocol, get_protocol
from posecast.evaluation.resolve import family_of, table_of
from posecast.skeleton import get_skeleton

__all__ = [
    "result_table",
    "render_table",
    "csv_text",
    "latex_text",
    "markdown_cell",
    "format_result",
    "result_key",
    "until_rows",
    "per_action_rows",
    "mpjpe_rows",
]

#: Martinez's per-action Euler error is printed with 3 decimals (the SPL paper's Table 6)
PER_ACTION_DIGITS = 3


def result_key(metric, protocol: Protocol) -> str:
    """The key of ``metric`` in a result of ``protocol`` (``mpjpe{predicted}`` → ``mpjpe22`` on H3.6M)."""
    return metric.key_for(get_skeleton(protocol.skeleton)) if "{" in metric.key else metric.key


def result_table(result: dict) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of strings for one scored result (the ``posecast score --json`` dict), in the
    table of its protocol (``resolve.table_of``)."""
    protocol = get_protocol(result["protocol"])
    return table_of(protocol).rows(result, protocol)


def mpjpe_rows(result: dict, protocol: Protocol) -> tuple[list[str], list[list[str]]]:
    """Per action and their average at the result's horizons, each tabled metric of the family (MPJPE); with
    more than one, a first column names the metric."""
    frames = result["report_frames"]
    metrics = family_of(protocol).tabled()
    header = ["milliseconds", *(str(ms) for ms in result["horizons_ms"])]
    rows = []
    for metric in metrics:
        key, digits = result_key(metric, protocol), metric.digits
        block = [
            [action, *(f"{values[key][f]:.{digits}f}" for f in frames)] for action, values in result["actions"].items()
        ]
        block.append(["average", *(f"{result['average'][key][f]:.{digits}f}" for f in frames)])
        rows += [[metric.label, *row] for row in block] if len(metrics) > 1 else block
    return (["metric", *header] if len(metrics) > 1 else header), rows


def per_action_rows(result: dict, protocol: Protocol) -> tuple[list[str], list[list[str]]]:
    """The per-frame Euler error per action at the protocol's report frames."""
    labels = dict(zip(protocol.report_frames, protocol.report_ms))
    frames = [f for f in protocol.report_frames if f < len(next(iter(result["srnn_euler"].values())))]
    header = ["milliseconds", *(str(labels[f]) for f in frames)]
    rows = [
        [action, *(f"{values[f]:.{PER_ACTION_DIGITS}f}" for f in frames)]
        for action, values in result["srnn_euler"].items()
    ]
    return header, rows


def until_rows(result: dict, protocol: Protocol) -> tuple[list[str], list[list[str]]]:
    """One row per tabled metric of the family, one column per horizon: the values until t."""
    horizons = [int(h) for h in result["until"]]
    header = ["milliseconds", *(str(ms_at_frame(h, protocol.fps)) for h in horizons)]
    rows = []
    for metric in family_of(protocol).tabled():
        rows.append([metric.label, *(f"{result['until'][str(h)][metric.column]:.{metric.digits}f}" for h in horizons)])
    return header, rows


#: LaTeX's special characters in text (and a line break, which would end the row)
_LATEX = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "±": r"$\pm$",
}


def _one_line(text: str) -> str:
    """A cell on one line: a label's line breaks would end a Markdown or LaTeX row (and misalign a text table)."""
    return " ".join(str(text).splitlines())


def latex_text(text: str) -> str:
    r"""``text`` as LaTeX prints it literally (labels and captions: ``a_b & 5%`` → ``a\_b \& 5\%``)."""
    return "".join(_LATEX.get(c, c) for c in _one_line(text))


def markdown_cell(text: str) -> str:
    """``text`` as one Markdown table cell: a ``|`` would end the cell, a line break the row."""
    return _one_line(text).replace("\\", "\\\\").replace("|", "\\|")


def csv_text(rows: list[list]) -> str:
    """Rows as CSV through the ``csv`` module: cells holding a comma, a quote or a line break are quoted."""
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows(rows)
    return buffer.getvalue()


def render_table(header: list[str], rows: list[list[str]], *, style: str = "text") -> str:
    """Render a table as ``text`` (aligned columns), ``markdown``, ``csv`` or ``latex``; each format escapes what
    it must in the cells (labels may hold ``|``, ``&``, ``%``, ``#``, ``"``, ``,`` or a line break)."""
    if style == "csv":
        return csv_text([header, *rows])
    if style == "markdown":
        lines = ["| " + " | ".join(map(markdown_cell, header)) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(map(markdown_cell, cells)) + " |" for cells in rows]
        return "\n".join(lines) + "\n"
    if style == "latex":

        def tex(cells):
            return " & ".join(map(latex_text, cells)) + r" \\"

        body = [r"\begin{tabular}{l" + "r" * (len(header) - 1) + "}", r"\toprule", tex(header), r"\midrule"]
        body += [tex(cells) for cells in rows] + [r"\bottomrule", r"\end{tabular}"]
        return "\n".join(body) + "\n"
    if style != "text":
        raise ValueError(f"unknown table style {style!r}")
    header, rows = [_one_line(c) for c in header], [[_one_line(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    fmt = lambda cells: "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths)))  # noqa: E731
    return "\n".join([fmt(header), *(fmt(r) for r in rows)]) + "\n"


def format_result(result: dict, *, style: str = "text", title: str | None = None) -> str:
    """A titled table for one result."""
    protocol = get_protocol(result["protocol"])
    what = table_of(protocol).title(protocol)
    heading = title or f"{protocol.name} · {result['n_samples']} samples · {what}"
    table = render_table(*result_table(result), style=style)
    return f"{heading}\n{table}" if style == "text" else table
