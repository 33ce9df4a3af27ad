"""The metric families: every protocol resolves its family's parts, the criteria compute what they say,
and a third family is one entry that `baseline`, `score`, `report`, validation and the viewer follow."""

from __future__ import annotations

import dataclasses
import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch

from posecast.cli import main
from posecast.errors import InputError
from posecast.evaluation import FAMILIES, get_protocol, list_protocols, register_family, register_protocol, score
from posecast.evaluation.family_mpjpe import MPJPE, MPJPE_METRICS
from posecast.evaluation.protocols import PROTOCOLS
from posecast.evaluation.report import LAYOUTS
from posecast.evaluation.resolve import criterion_of, family_of, table_of
from posecast.evaluation.runner import baseline_forecaster, evaluate_samples
from posecast.evaluation.samples import protocol_samples
from posecast.evaluation.tables import result_table
from posecast.evaluation.viewer import forecasters_view_set
from posecast.metrics.entries import Metric, metric_registry
from posecast.rotations import REPRESENTATION_SIZES
from posecast.skeleton import get_skeleton
from posecast.training.validation import make_validator
from posecast.viz.plots import plot_error_curves

SRC = Path(__file__).resolve().parents[2] / "src" / "posecast"


@pytest.mark.parametrize("name", list_protocols())
def test_every_protocol_resolves_its_family_table_and_criterion(name):
    proto = get_protocol(name)
    family = family_of(proto)
    assert family is FAMILIES[proto.metric]
    assert table_of(proto) in family.tables.values() and criterion_of(proto) in family.criteria.values()
    assert set(table_of(proto).report_layouts) <= set(LAYOUTS)
    assert family.representation in (*REPRESENTATION_SIZES, "xyz")


@pytest.mark.parametrize(
    "field, value",
    [("metric", "angles"), ("layout", "until"), ("validation", "euler_mean")],
)
def test_a_part_the_family_lacks_is_refused_at_registration(field, value):
    entry = dataclasses.replace(PROTOCOLS["h36m-3d-8"], name="h36m-3d-bad", **{field: value})
    with pytest.raises(ValueError, match=f"h36m-3d-bad: {field}={value!r}"):
        register_protocol(entry)
    assert "h36m-3d-bad" not in PROTOCOLS


def test_a_second_family_of_a_name_is_refused():
    with pytest.raises(ValueError, match="already registered"):
        register_family(MPJPE)


@pytest.mark.parametrize(
    "family, criterion, expected",
    [
        # protocol: docs/protocols/rotation.md#tables-sums-until-t-and-the-auc — "until t" sums per-frame means
        ("rotation", "joint_angle_sum", 1.0 + 2.0 + 6.0),
        ("rotation", "euler_mean", (3.0 + 5.0 + 10.0) / 3),
        ("mpjpe", "mpjpe_mean", (20.0 + 40.0 + 90.0) / 3),
    ],
)
def test_criteria_reduce_the_per_frame_curve_they_name(family, criterion, expected):
    per_frame = {"joint_angle": [1.0, 2.0, 6.0], "euler": [3.0, 5.0, 10.0], "mpjpe": [20.0, 40.0, 90.0]}
    assert FAMILIES[family].criteria[criterion](per_frame) == pytest.approx(expected)


@pytest.mark.parametrize("name", list(FAMILIES))
def test_error_curves_carry_the_family_labels(name):
    curves = FAMILIES[name].curves
    result = {"protocol": "x", "fps": 25.0, "per_frame": {metric: [1.0, 2.0, 3.0] for metric in curves}}
    fig = plot_error_curves({"run": result}, metrics=curves)
    assert [ax.get_ylabel() for ax in fig.axes] == list(curves.values())


def test_no_module_branches_on_a_family_or_layout_name():
    """The family is asked, not named: no `metric == "..."` / `layout == "..."` tests outside the registries."""
    # a protocol's fields, reached as `protocol.`/`proto.`/`samples.protocol.` (a render style's layout is not one)
    branch = re.compile(r"(proto\w*|\)|self)\.(metric|layout|validation|criterion)\s*[!=]=\s*[\"']")
    found = [
        f"{path.relative_to(SRC)}:{n}"
        for path in sorted(SRC.rglob("*.py"))
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if branch.search(line)
    ]
    assert found == []


# ------------------------------------------------------------------------------- a third family


def _in_cm(result: dict) -> dict:
    """A positions result (mm) in centimetres: every error divided by 10."""

    def cm(values):
        return [v / 10 for v in values]

    return {
        **result,
        "unit": "cm",
        "per_frame": {m: cm(v) for m, v in result["per_frame"].items()},
        "actions": {a: {m: cm(v) for m, v in values.items()} for a, values in result["actions"].items()},
        "average": {m: cm(v) for m, v in result["average"].items()},
        "at_ms": {ms: {m: v / 10 for m, v in values.items()} for ms, values in result["at_ms"].items()},
    }


# MPJPE in cm: the positions family's prediction, parsing and table, its own unit, scores and labels
CENTIMETRES = dataclasses.replace(
    MPJPE,
    name="mpjpe-cm",
    description="MPJPE in cm",
    unit="cm",
    score_windows=lambda pred, samples: _in_cm(MPJPE.score_windows(pred, samples)),
    score=lambda pred, target, **kwargs: _in_cm(MPJPE.score(pred, target, **kwargs)),
    metrics=metric_registry(
        "mpjpe-cm metric",
        *(dataclasses.replace(m, unit="cm", curve=m.curve and "MPJPE (cm)") for m in MPJPE_METRICS.values()),
    ),
    view=dataclasses.replace(MPJPE.view, metric="MPJPE in cm"),
)


@pytest.fixture
def centimetres_protocol():
    register_family(CENTIMETRES)
    try:
        yield register_protocol(dataclasses.replace(PROTOCOLS["h36m-3d-8"], name="h36m-3d-8-cm", metric="mpjpe-cm"))
    finally:
        PROTOCOLS.pop("h36m-3d-8-cm", None)
        FAMILIES.pop("mpjpe-cm")


def test_a_new_family_is_one_entry(centimetres_protocol, small_h36m_store, tmp_path, capsys):
    store = str(small_h36m_store)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the small folder holds 2 of 15 actions
        for name in ("h36m-3d-8", "h36m-3d-8-cm"):
            args = ["baseline", "zero-velocity", "--protocol", name, "--data", store, "--json", str(tmp_path / name)]
            assert main(args) == 0
    printed = capsys.readouterr().out
    assert "MPJPE (cm, all 32 joints) per action" in printed
    mm, cm = (json.loads((tmp_path / name).read_text()) for name in ("h36m-3d-8", "h36m-3d-8-cm"))
    assert cm["protocol"] == "h36m-3d-8-cm" and cm["unit"] == "cm" and cm["n_samples"] == mm["n_samples"]
    for key in ("mpjpe", "mpjpe22"):
        torch.testing.assert_close(
            torch.tensor(cm["average"][key], dtype=torch.float64),
            torch.tensor(mm["average"][key], dtype=torch.float64) / 10,
            rtol=1e-12,
            atol=0,
        )
    assert main(["report", str(tmp_path / "h36m-3d-8-cm"), "--out", str(tmp_path / "report")]) == 0
    assert "average" in (tmp_path / "report" / "report-3d.csv").read_text()

    skeleton = get_skeleton("h36m")
    zero_velocity = baseline_forecaster("zero-velocity", skeleton=skeleton, protocol="h36m-3d-8-cm")
    assert zero_velocity.rep == "xyz"  # the family's representation
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        validate_mm, validate_cm = (make_validator(small_h36m_store, protocol=p) for p in ("h36m-3d-8", "h36m-3d-8-cm"))
        samples = protocol_samples(small_h36m_store, "h36m-3d-8-cm")
    assert validate_cm(zero_velocity) == pytest.approx(validate_mm(zero_velocity) / 10, rel=1e-12)
    view = forecasters_view_set({"zero-velocity": zero_velocity}, samples, windows=2)
    assert view.metric == "MPJPE in cm" and view.units == "mm"
    assert view.error_joints == tuple(skeleton.position_joints)

    # the flat-array path: pred == target scores 0; an offset of 10 mm in every coordinate is √300 mm = √3 cm
    rng = np.random.default_rng(0)
    target = rng.normal(0.0, 400.0, size=(3, 4, 32 * 3))
    exact = score(target, target, protocol="h36m-3d-8-cm")
    assert exact["unit"] == "cm" and max(exact["per_frame"]["mpjpe22"]) == 0.0
    shifted = score(target + 10.0, target, protocol="h36m-3d-8-cm")
    torch.testing.assert_close(
        torch.tensor(shifted["per_frame"]["mpjpe22"], dtype=torch.float64),
        torch.full((4,), np.sqrt(300) / 10, dtype=torch.float64),
    )


def test_a_positions_model_on_a_rotation_protocol_names_the_positions_protocols(small_h36m_store):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        samples = protocol_samples(small_h36m_store, "h36m-srnn")
    xyz = baseline_forecaster("zero-velocity", skeleton=get_skeleton("h36m"), protocol="h36m-3d-8")
    positions = [p for p in list_protocols() if family_of(p).representation == "xyz"]
    with pytest.raises(
        InputError, match=f"rotation protocol h36m-srnn; use a positions protocol \\({', '.join(positions)}\\)"
    ):
        evaluate_samples(xyz, samples)


# ------------------------------------------------------------------------------- a new metric


# one small data source per dataset (synthetic stands in for AMASS), as tests/evaluation/test_protocols.py
_DATA = {"amass": "synthetic", "h36m": "small_h36m_store", "cmu": "small_cmu_store", "humaneva": "small_humaneva_store"}


def _largest_gap(pred: torch.Tensor, target: torch.Tensor, skeleton) -> torch.Tensor:
    """(N, T): the largest difference of any value of a frame (a rotation entry, a coordinate in mm)."""
    return (pred.to(torch.float64) - target.to(torch.float64)).flatten(2).abs().amax(-1)


def _largest_gap_of_k(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """(n,): the largest difference of any value of any future (n, K, T, D) from the truth (n, T, D) (metres)."""
    return (pred.to(torch.float64) - target.to(torch.float64)[:, None]).flatten(1).abs().amax(-1)


@pytest.fixture(params=list(FAMILIES))
def family_with_a_new_metric(request):
    family = FAMILIES[request.param]
    headline = next(iter(family.metrics.values()))
    # the family's tables aggregate every metric alike (until-t sums, at t, or a mean over windows of one value a
    # window of K futures: the stochastic family's, whose metrics compute themselves per window)
    per_window = headline.aggregation == "mean"
    metric = Metric(
        "largest_gap",
        "Largest gap",
        family.unit,
        4,
        headline.aggregation,
        legend="the largest difference of any value of a frame, mean over the windows.",
        curve=None if per_window else "largest gap (a metric of the test)",
        per_frame=None if per_window else _largest_gap,
        per_window=_largest_gap_of_k if per_window else None,
    )
    family.metrics.add(metric.key, metric)
    try:
        yield family, metric
    finally:
        family.metrics.pop(metric.key)


def test_a_new_metric_is_one_entry(family_with_a_new_metric, request, tmp_path, capsys):
    """A metric added to a family is scored (``score``'s JSON), printed (tables), compared and explained
    (``posecast report``) and drawn (the error curves), with no other change."""
    family, metric = family_with_a_new_metric
    proto = next(p for p in PROTOCOLS.values() if p.metric == family.name and p.dataset in _DATA)
    data = _DATA[proto.dataset]
    data = data if data == "synthetic" else request.getfixturevalue(data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the small folders hold 2 of 15 (8) actions
        samples = protocol_samples(data, proto)
    skeleton = samples.scoring_skeleton()
    target = family.windows(samples.target, skeleton)
    pred = (target[:, None] if family.sampled else target) + np.float32(0.01)  # one future a window: K = 1
    more = {"seed": family.windows(samples.seed, skeleton)} if family.sampled else {}

    # score's JSON: the metric's values are its function's on the parsed arrays, averaged over windows
    result = score(pred, target, protocol=proto.name, skeleton=skeleton, rep=None, actions=samples.actions, **more)
    parsed = [family.parse(x, skeleton=skeleton, rep=None, name=n) for x, n in ((pred, "pred"), (target, "target"))]
    if metric.per_window is not None:
        ((_, futures),) = parsed[0].chunks()  # K futures a window, read a chunk at a time (here one)
        expected = _largest_gap_of_k(futures, parsed[1]).mean()
        torch.testing.assert_close(torch.tensor(result["rules"]["all"][metric.key], dtype=torch.float64), expected)
    else:
        expected = _largest_gap(*parsed, skeleton).mean(0)
        torch.testing.assert_close(torch.tensor(result["per_frame"][metric.key], dtype=torch.float64), expected)
    for horizon in result.get("until", {}).values():  # the "until t" tables sum it as the other metrics
        assert metric.column in horizon
    for action in result.get("actions", {}).values():  # the per-action tables hold it as the other metrics
        assert len(action[metric.key]) == proto.target_frames

    # the table score prints: a row of the metric, or a column (the stochastic table's rows are averaging rules)
    header, rows = result_table(result)
    printed = [row for row in rows if metric.label in row]
    if metric.label in header:
        printed = [[row[header.index(metric.label)]] for row in rows]
    assert printed and re.fullmatch(r"\d+\.\d{4}", printed[0][-1])  # its digits

    # the report: its legend line, its columns, its curve
    (tmp_path / "run.json").write_text(json.dumps({**result, "preset": "largest-gap"}))
    assert main(["report", str(tmp_path / "run.json"), "--out", str(tmp_path / "report")]) == 0
    text = (tmp_path / "report" / "report.md").read_text()
    assert f"- **{metric.label}**: {metric.legend}" in text
    assert all(metric.label in csv.read_text() for csv in (tmp_path / "report").glob("report-*.csv"))
    assert (tmp_path / "report" / "errors.png").stat().st_size > 0
    assert metric.label in capsys.readouterr().out
    figure = plot_error_curves({"run": result}, metrics=family.curves)
    assert metric.curve is None or metric.curve in [ax.get_ylabel() for ax in figure.axes]


def test_the_new_metric_is_gone_after_its_test():
    assert all("largest_gap" not in family.metrics for family in FAMILIES.values())
