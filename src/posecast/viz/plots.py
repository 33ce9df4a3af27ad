"""Metric plots from evaluation results: PCK curves per horizon (the paper's Fig. 8) and error-versus-
horizon curves.

Input: one evaluation result per run, in the JSON shape ``posecast score --json`` writes
(``RUN/eval/<protocol>.json``)::

    {"protocol": str, "n_samples": int, "fps": float,
     "per_frame": {"<metric>": [T], ..., "pck": {"<rho>": [T]}}, ...}

``per_frame`` holds one curve per metric of the protocol's metric family (a rotation result: ``euler``,
``joint_angle``, ``positional``, ``pck``); the error curves draw the metrics they are given (the report
passes the family's, ``MetricFamily.curves``), else every curve of the first result.

Each run (``{label: result}``, in order) is drawn in its colour of :mod:`posecast.viz.colors`, the colour
the renders and the viewer give the same list of models. Figures are built on
:class:`matplotlib.figure.Figure` with the Agg canvas, never through pyplot, so nothing opens a window
and no global figure state is touched.
"""

from __future__ import annotations

import json
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from posecast.data.frames import frame_times_ms, frames_at_ms
from posecast.errors import InputError, require_file
from posecast.metrics import auc_threshold_count
from posecast.viz.colors import track_colors

__all__ = [
    "load_result",
    "pck_until",
    "plot_pck",
    "plot_error_curves",
    "save_figure",
]


def load_result(source: str | Path | Mapping) -> dict:
    """An evaluation result from a JSON file or an already-loaded mapping; checks its shape.

    Raises :class:`InputError` naming the file for a missing file, bad JSON, or a missing
    ``per_frame`` table.
    """
    where = "result"
    if isinstance(source, Mapping):
        result = dict(source)
    else:
        path = Path(source)
        where = str(path)
        require_file(path)
        try:
            result = json.loads(path.read_text())
        except json.JSONDecodeError as err:
            raise InputError(f"{path}:{err.lineno}: not valid JSON: {err.msg}") from None
    per_frame = result.get("per_frame") if isinstance(result, dict) else None
    if not isinstance(per_frame, Mapping):
        raise InputError(f"{where}: no 'per_frame' table (expected the 'posecast score --json' shape)")
    return result


def pck_until(result: Mapping, t: int) -> tuple[np.ndarray, np.ndarray]:
    """PCK at horizon ``t`` frames: thresholds (R,) ascending and the mean over frames 1..t (R,)."""
    pck = result["per_frame"].get("pck")
    if not pck:
        raise InputError("result has no per-frame PCK values")
    thresholds = sorted(pck, key=float)
    values = np.asarray([pck[k] for k in thresholds], dtype=np.float64)  # (R, T)
    if t < 1 or t > values.shape[1]:
        raise InputError(f"horizon of {t} frames is outside the {values.shape[1]} scored frames")
    # protocol: docs/protocols/rotation.md#tables-sums-until-t-and-the-auc — the "until t" PCK is the mean
    # (not the sum) of the per-frame values.
    return np.asarray([float(k) for k in thresholds]), values[:, :t].mean(axis=1)


def _fps(result: Mapping, fps: float | None) -> float:
    if fps is not None:
        return float(fps)
    if "fps" not in result:  # results carry their protocol's frame rate (posecast.evaluation)
        raise InputError(f"result of protocol {result.get('protocol')!r} states no fps: pass fps= explicitly")
    return float(result["fps"])


def _new_figure(num_panels: int, *, panel_size: tuple[float, float], dpi: int) -> Figure:
    fig = Figure(figsize=(panel_size[0] * num_panels, panel_size[1]), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def plot_pck(
    results: Mapping[str, Mapping | str | Path],
    *,
    horizons_ms: Sequence[float] = (100, 200, 300, 400),
    fps: float | None = None,
    limit_thresholds: bool = True,
    panel_size: tuple[float, float] = (3.2, 3.0),
    dpi: int = 100,
) -> Figure:
    """PCK versus threshold ρ, one panel per horizon, one line per run (``{label: result}``).

    ``fps``: the frame rate of the target frames; by default each result's ``fps``.
    A horizon of ``ms`` milliseconds is ``frames_at_ms(ms, fps)`` frames (at least 1). ``limit_thresholds``:
    use only the thresholds :func:`posecast.metrics.auc_threshold_count` gives for that horizon, as Fig. 8 does.
    """
    loaded = {label: load_result(r) for label, r in results.items()}
    if not loaded:
        raise InputError("plot_pck needs at least one result")
    fig = _new_figure(len(horizons_ms), panel_size=panel_size, dpi=dpi)
    axes = fig.subplots(1, len(horizons_ms), squeeze=False, sharey=True)[0]
    colors = track_colors(list(loaded))  # each run in its colour of the renders and the viewer
    for ax, ms in zip(axes, horizons_ms):
        for label, result in loaded.items():
            t = max(1, frames_at_ms(ms, _fps(result, fps)))
            rho, pck = pck_until(result, t)
            if limit_thresholds:
                rho, pck = rho[: auc_threshold_count(t)], pck[: auc_threshold_count(t)]
            ax.plot(rho, pck, marker="o", markersize=3, label=label, color=colors[label])
        ax.set_title(f"{ms:g} ms")
        ax.set_xlabel("threshold ρ (thigh units)")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("PCK")
    axes[0].set_ylim(0.0, 1.02)
    _legend(fig, axes[0])
    return fig


def plot_error_curves(
    results: Mapping[str, Mapping | str | Path],
    *,
    metrics: Mapping[str, str] | Sequence[str] | None = None,
    fps: float | None = None,
    cumulative: bool = False,
    panel_size: tuple[float, float] = (3.6, 3.0),
    dpi: int = 100,
) -> Figure:
    """Error versus prediction horizon (ms), one panel per metric, one line per run.

    ``metrics``: per-frame metric names, or ``{name: axis label}`` (a protocol's metric family has them:
    ``resolve.family_of(protocol).curves``); a bare name labels its own axis. None: every per-frame curve
    (a list, not PCK's per-threshold table) of the first result.

    ``cumulative``: plot the "until t" sums (the numbers of the SPL paper's Tables 5 and 7) instead of
    the per-frame values. Frame i (1-based) of the target sits at ``frame_times_ms(i, fps)`` ms.
    """
    loaded = {label: load_result(r) for label, r in results.items()}
    if not loaded:
        raise InputError("plot_error_curves needs at least one result")
    if metrics is None:
        first = next(iter(loaded.values()))["per_frame"]
        metrics = [name for name, values in first.items() if isinstance(values, list)]
    labels = dict(metrics) if isinstance(metrics, Mapping) else {metric: metric for metric in metrics}
    fig = _new_figure(len(labels), panel_size=panel_size, dpi=dpi)
    axes = fig.subplots(1, len(labels), squeeze=False)[0]
    colors = track_colors(list(loaded))  # each run in its colour of the renders and the viewer
    for ax, (metric, axis_label) in zip(axes, labels.items()):
        for label, result in loaded.items():
            if metric not in result["per_frame"]:
                raise InputError(f"result {label!r} has no per-frame {metric!r} values")
            values = np.asarray(result["per_frame"][metric], dtype=np.float64)  # (T,)
            if cumulative:
                # protocol: docs/protocols/rotation.md#tables-sums-until-t-and-the-auc — "until t" = sum over 1..t
                values = np.cumsum(values)
            ms = frame_times_ms(np.arange(1, len(values) + 1), _fps(result, fps))  # (T,) exact, not rounded
            ax.plot(ms, values, label=label, color=colors[label])
        ax.set_xlabel("horizon (ms)")
        ax.set_ylabel(("sum of " if cumulative else "") + axis_label)
        ax.grid(True, alpha=0.3)
    _legend(fig, axes[0])
    return fig


#: characters a legend line holds before a label wraps
_LEGEND_WIDTH = 40


def _legend(fig: Figure, ax) -> None:
    """One legend for the figure, under its panels: labels wrapped at :data:`_LEGEND_WIDTH` characters, as many
    columns as the figure's width holds, and the figure taller by the legend's lines, so that a long label
    (a run's differing keys and seeds) neither covers the curves nor runs off the figure."""
    handles, labels = ax.get_legend_handles_labels()
    wrapped = [textwrap.fill(label, _LEGEND_WIDTH, break_long_words=True) for label in labels]
    columns = max(1, min(len(wrapped), int(fig.get_figwidth() // 3.4)))  # ~3.4 in holds 40 small characters
    rows = [wrapped[i : i + columns] for i in range(0, len(wrapped), columns)]
    lines = sum(max(label.count("\n") + 1 for label in row) for row in rows)
    fig.set_figheight(fig.get_figheight() + 0.2 * lines + 0.2)
    fig.legend(handles, wrapped, loc="outside lower center", ncols=columns, fontsize="small", frameon=False)


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix: png, pdf, svg); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path
