"""Metric families: what a protocol predicts, how it scores and in which unit, its metrics, its tables,
its validation criterion and what the viewer shows — one :class:`MetricFamily` entry each.

``Protocol.metric`` names a family and ``resolve.family_of(protocol)`` returns it; ``Protocol.layout``
picks one of the family's :class:`Table` shapes and ``Protocol.validation`` one of its criteria. The
runner, the flat-array :func:`~posecast.evaluation.scoring.score`, the tables, reports, validation and the
viewer read these fields instead of testing the family's name, and iterate ``MetricFamily.metrics`` (one
:class:`~posecast.metrics.entries.Metric` entry a metric) instead of spelling metric names. This module is a
leaf of types: the built-in families (``rotation``, ``mpjpe``) are built on the scoring and table code in
:mod:`posecast.evaluation.family_rotation` and :mod:`posecast.evaluation.family_mpjpe`, which the
registry imports on its first read (and ``stochastic``, K futures a window:
:mod:`posecast.evaluation.family_stochastic`). A new family is one :func:`register_family` call (and its tests).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from posecast.metrics.entries import Metric
from posecast.registry import Registry

if TYPE_CHECKING:  # the types the fields take; the score path loads no model code
    import numpy as np
    import torch

    from posecast.evaluation.protocols import Protocol
    from posecast.evaluation.samples import ProtocolSamples
    from posecast.forecaster import Forecaster
    from posecast.skeleton import Skeleton

__all__ = ["MetricFamily", "Table", "FamilyView", "FAMILIES", "register_family"]


@dataclass(frozen=True)
class Table:
    """One table shape (``Protocol.layout``).

    rows(result, protocol): ``posecast score``'s (header, rows) of strings for one result.
    title(protocol): what the values are, for the heading of that table.
    compare(groups, horizons_ms, protocol, numbers): ``posecast report``'s (header, rows) over runs.
    report_layouts: the horizon sets (``posecast.evaluation.report.LAYOUTS``) a report prints by default.
    legend: Markdown lines on how to read the report's tables; with ``metric_legends``, each tabled
        metric's ``legend`` follows as a line of its own (:meth:`MetricFamily.legend`).
    caption(protocol, header, rows): the report table's caption (None: ``title(protocol)``, and the actions the
        average covers); heading: the report's section heading of the table.
    """

    rows: Callable[[dict, Protocol], tuple[list[str], list[list[str]]]]
    title: Callable[[Protocol], str]
    compare: Callable[[dict, tuple[int, ...], Protocol, bool], tuple[list[str], list[list]]]
    report_layouts: tuple[str, ...]
    legend: tuple[str, ...] = ()
    metric_legends: bool = True
    caption: Callable[[Protocol, list[str], list[list]], str] | None = None
    heading: str = "per action"


@dataclass(frozen=True)
class FamilyView:
    """What ``posecast view`` shows for the family: every track as joint positions (N, T, J, 3).

    truth(exp-maps (N, T, J, 3), skeleton): the data's seed or target as positions.
    prediction(predicted, true positions, skeleton): the family's predictions (:attr:`MetricFamily.predict`)
        as positions, the joints the model does not predict filled in.
    units, metric: the page's legend of positions and window errors; error_joints(skeleton): the joints
        a window's error averages over (None: the major joints).
    """

    truth: Callable[[np.ndarray, Skeleton], np.ndarray]
    prediction: Callable[[torch.Tensor, np.ndarray, Skeleton], np.ndarray]
    units: str
    metric: str
    error_joints: Callable[[Skeleton], tuple[int, ...] | None] = lambda skeleton: None


@dataclass(frozen=True)
class MetricFamily:
    """One way of predicting and scoring a protocol's windows.

    representation: what a baseline runs in (``"rotmat"``, ``"xyz"``); unit: of the headline error.
    metrics: the family's metrics, in the order tables print them (a registry: ``metrics.add(key, Metric(...))``
        adds one to everything that shows the family's metrics).
    predict(forecaster, samples): the predictions of every window that ``score_windows`` takes.
    score_windows(pred, samples): the result dict (``posecast score --json``) against the windows' truth.
    parse(array, skeleton=, rep=, name=): one flat array of ``posecast score`` → what ``score`` takes.
    score(pred, target, protocol=, skeleton=, actions=, seed=): the result dict from parsed arrays (``seed``:
        the parsed true seed or None).
    tables: ``{Protocol.layout: Table}``; criteria: ``{Protocol.validation: per_frame → float}``, lower is better.
    result_keys: the tables a result of the family holds besides ``per_frame`` (result files are checked for them).
    pck: whether the report draws PCK curves.
    windows(exp-maps (N, T, J, 3), skeleton): a window's seed or target as ``score`` takes it (``posecast
        windows``); None: the family's windows cannot be exported. (The samples' poses: exp-maps, or positions
        where the protocol's sampler reads positions.)
    window_arrays(samples): more arrays of the windows file (``posecast windows``) than seed, target and names.
    evaluate(forecaster, samples, **options): predict and score in one pass, chunk by chunk (memory bounded);
        None: ``score_windows(predict(...))``. options: the names of the options ``evaluate`` and ``score`` take
        (``posecast evaluate --samples K`` is ``samples``); a family without them takes none.
    sampled: its predictions hold K samples a window (N, K, T, …); ``score`` then also takes the windows'
        ``seed`` and names (``subjects``, ``sequences``, ``starts``).
    """

    name: str
    description: str
    representation: str
    unit: str
    metrics: Registry[Metric]
    predict: Callable[[Forecaster, ProtocolSamples], torch.Tensor]
    score_windows: Callable[[torch.Tensor, ProtocolSamples], dict]
    parse: Callable[..., torch.Tensor]
    score: Callable[..., dict]
    tables: Mapping[str, Table]
    criteria: Mapping[str, Callable[[Mapping], float]]
    result_keys: tuple[str, ...]
    view: FamilyView
    pck: bool = False
    windows: Callable[[np.ndarray, Skeleton], np.ndarray] | None = None
    window_arrays: Callable[[ProtocolSamples], dict] | None = None
    evaluate: Callable[..., dict] | None = None
    options: tuple[str, ...] = ()
    sampled: bool = False

    @property
    def curves(self) -> dict[str, str]:
        """``{per-frame metric: axis label}`` of the report's error curves: each metric with a ``curve``."""
        return {metric.key: metric.curve for metric in self.metrics.values() if metric.curve}

    def tabled(self) -> list[Metric]:
        """The metrics the family's tables print, in order."""
        return [metric for metric in self.metrics.values() if metric.tabled]

    def legend(self, table: Table) -> tuple[str, ...]:
        """The report's lines on how to read ``table``: its own, then a line per tabled metric that has a legend."""
        lines = [f"- **{m.label}**: {m.legend}" for m in self.tabled() if m.legend] if table.metric_legends else []
        return (*table.legend, *([""] if table.legend and lines else []), *lines)


#: the registered families; the first read imports the built-in ones
FAMILIES: Registry[MetricFamily] = Registry(
    "metric family",
    builtins=(
        "posecast.evaluation.family_rotation",
        "posecast.evaluation.family_mpjpe",
        "posecast.evaluation.family_stochastic",
    ),
)


def register_family(family: MetricFamily) -> MetricFamily:
    """Add ``family`` to the registry; a second family of the same name is an error."""
    return FAMILIES.add(family.name, family)
