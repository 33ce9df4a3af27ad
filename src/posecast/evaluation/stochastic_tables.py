"""The stochastic protocols' tables: one result (``posecast score``, ``evaluate``, ``baseline``) and the report's
comparison of runs beside the published rows, rows model × averaging rule, columns APD ADE FDE MMADE MMFDE
[CMD FID] (docs/protocols/stochastic.md#tables)."""

from __future__ import annotations

import math

from posecast.evaluation.protocols import Protocol
from posecast.evaluation.report import STD_NOTE, _cell
from posecast.evaluation.resolve import family_of
from posecast.evaluation.stochastic_scoring import CMD_CONSTANTS, settings_of
from posecast.metrics.multimodal import AVERAGING_RULES
from posecast.skeleton import get_skeleton

__all__ = ["stochastic_rows", "stochastic_title", "stochastic_comparison", "stochastic_caption", "STOCHASTIC_LEGEND"]

_MISSING = "—"


def _columns(results: list[dict], protocol: Protocol, *, tabled: bool) -> list:
    """The family's metrics the results hold (the tabled ones only, or all), in the family's order."""
    metrics = family_of(protocol).metrics.values()
    return [
        m
        for m in metrics
        if (m.tabled or not tabled)
        and any(m.key in result["rules"][rule] for result in results for rule in result["rules"])
    ]


def _value(rule: dict, metric) -> str:
    value = rule.get(metric.key)
    if value is None:
        return _MISSING
    text = f"{value:.{metric.digits}f}"
    spread = rule.get(f"{metric.key}_std")
    return f"{text} ± {spread:.{metric.digits}f}" if spread else text


def stochastic_rows(result: dict, protocol: Protocol) -> tuple[list[str], list[list[str]]]:
    """One row per averaging rule: its windows, K, and every metric of the family the result holds (the per-joint
    means too)."""
    metrics = _columns([result], protocol, tabled=False)
    header = ["rule", "windows", "K", *(m.label for m in metrics)]
    rows = [
        [rule, str(values["num_windows"]), str(result["samples"]), *(_value(values, m) for m in metrics)]
        for rule, values in result["rules"].items()
    ]
    return header, rows


def stochastic_title(protocol: Protocol) -> str:
    joints = len(get_skeleton(protocol.skeleton).position_joints)
    return (
        f"metres, the L2 norm of a frame's whole pose vector ({joints} joints: about √{joints} ≈ "
        f"{math.sqrt(joints):.1f}× a per-joint error; '/joint': per-joint means), both averaging rules"
    )


def _benchmark(result: dict, protocol: Protocol) -> bool:
    """Whether a result is of the benchmark's windows and K, where published rows compare."""
    settings = settings_of(protocol)
    same = result["n_samples"] == settings.windows and result.get("samples") == settings.samples
    return same and (not settings.windows_sha256 or result.get("windows_sha256") == settings.windows_sha256)


def stochastic_comparison(groups: dict, ms: tuple[int, ...], protocol: Protocol, numbers: bool = False):
    """Rows (model, rule) — mean ± std over the seeds of a row — then the published rows (where every run scored the
    benchmark's windows at its K), columns: rule, windows, K, the tabled metrics (CMD, FID where any run has them)."""
    settings = settings_of(protocol)
    results = [r.result for runs in groups.values() for r in runs]
    metrics = _columns(results, protocol, tabled=True)
    fid = next((r["fid"] for r in results if "fid" in r), None)
    labels = [m.label for m in metrics]
    if fid is not None:  # the FID column says which initial state (never unlabelled)
        state = "random initial state, seeds " + ", ".join(map(str, fid["seeds"])) if fid["seeds"] else "zero state"
        labels = [f"{label} ({state})" if m.key == "fid" else label for m, label in zip(metrics, labels)]
    header = ["model", "rule", "windows", "K", *labels]
    rows = []
    for label, runs in groups.items():
        k = {r.result["samples"] for r in runs}
        shown = label if k == {settings.samples} else f"{label} (K = {', '.join(map(str, sorted(k)))})"
        for rule in AVERAGING_RULES:
            counts = sorted({r.result["rules"][rule]["num_windows"] for r in runs})
            cells = []
            for m in metrics:
                values = [r.result["rules"][rule].get(m.key) for r in runs]
                present = [v for v in values if v is not None]
                cells.append(_cell(present, m.digits, numbers) if present else _missing(numbers))
            rows.append([shown, rule, "/".join(map(str, counts)), "/".join(map(str, sorted(k))), *cells])
    if settings.published and results and all(_benchmark(r, protocol) for r in results):
        counts = {rule: str(results[0]["rules"][rule]["num_windows"]) for rule in AVERAGING_RULES}
        for row in settings.published:
            cells = [
                _cell([row.values[m.key]], m.digits, numbers) if m.key in row.values else _missing(numbers)
                for m in metrics
            ]
            name = f"{row.model} (published: {row.source})"
            rows.append([name, row.rule, counts.get(row.rule, _MISSING), str(settings.samples), *cells])
    return header, rows


def _missing(numbers: bool):
    return (float("nan"), None) if numbers else _MISSING


def stochastic_caption(protocol: Protocol, header: list[str], rows: list[list]) -> str:
    """K, the unit (metres, the whole-pose L2 norm), each rule's window count, the published rows' rules."""
    settings = settings_of(protocol)
    joints = len(get_skeleton(protocol.skeleton).position_joints)
    counts = {}
    for row in rows:
        if row[1] in AVERAGING_RULES and "(published" not in str(row[0]):
            counts.setdefault(row[1], row[2])
    caption = (
        f"{protocol.name}: APD, ADE, FDE, MMADE, MMFDE in metres, the L2 norm of a frame's whole pose vector "
        f"({joints} joints: about √{joints} ≈ {math.sqrt(joints):.1f}× a per-joint error); K = {settings.samples} "
        "futures a window unless the K column says otherwise; each row averages the windows of its rule: "
        + "; ".join(f"{rule} = {count} windows" for rule, count in counts.items())
    )
    if "CMD" in header and settings.cmd in CMD_CONSTANTS:
        caption += f"; CMD with {CMD_CONSTANTS[settings.cmd].label}"
    if any("(published" in str(row[0]) for row in rows):
        caption += "; published rows: the papers' numbers, each under the rule its evaluation code uses"
    if any(" ± " in cell for row in rows for cell in row if isinstance(cell, str)):
        caption += f"; {STD_NOTE}"
    return caption


#: how to read the stochastic tables (a line for each tabled metric follows, ``Metric.legend``)
STOCHASTIC_LEGEND = (
    "How to read the tables (docs/protocols/stochastic.md): K futures a window; every distance is in metres, the "
    "L2 norm of a frame's **whole** flattened pose vector (not a per-joint mean); ADE, FDE, MMADE, MMFDE: **lower "
    "is better**; APD measures diversity (0 for one future). The rule of a row says which windows it averages: "
    "`all` (DLow, HumanMAC, BeLFusion) or `skip-singletons` (GSPS, STARS: windows whose multimodal set holds only "
    "themselves left out of every metric).",
)
