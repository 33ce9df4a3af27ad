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
from posecast.evaluation.families import MPJPE
from posecast.evaluation.protocols import PROTOCOLS
from posecast.evaluation.report import LAYOUTS
from posecast.evaluation.runner import baseline_forecaster, evaluate_samples
from posecast.evaluation.samples import protocol_samples
from posecast.evaluation.viewer import forecasters_view_set
from posecast.rotations import REPRESENTATION_SIZES
from posecast.skeleton import get_skeleton
from posecast.training.validation import make_validator
from posecast.viz.plots import plot_error_curves

SRC = Path(__file__).resolve().parents[2] / "src" / "posecast"


@pytest.mark.parametrize("name", list_protocols())
def test_every_protocol_resolves_its_family_table_and_criterion(name):
    proto = get_protocol(name)
    family = proto.family
    assert family is FAMILIES[proto.metric]
    assert proto.table in family.tables.values() and proto.criterion in family.criteria.values()
    assert set(proto.table.report_layouts) <= set(LAYOUTS)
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
        ("rotation", "joint_angle_sum", 1.0 + 2.0 + 6.0),  # protocol: SPEC §4 — "until t" sums per-frame means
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
    curves={"mpjpe": "MPJPE (cm)"},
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
    positions = [p for p in list_protocols() if get_protocol(p).family.representation == "xyz"]
    with pytest.raises(
        InputError, match=f"rotation protocol h36m-srnn; use a positions protocol \\({', '.join(positions)}\\)"
    ):
        evaluate_samples(xyz, samples)
