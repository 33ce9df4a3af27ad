"""One palette: a model keeps its colour across the report's curves, the renders and the viewer,
and the ground truth has a colour of its own."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_hex

from posecast.skeleton import CENTRE, LEFT, RIGHT, get_skeleton
from posecast.viz.colors import GROUND_TRUTH, GROUND_TRUTH_COLOR, MODEL_COLORS, side_shades, tint, track_colors
from posecast.viz.plots import plot_error_curves
from posecast.viz.render import RenderStyle, _tint
from posecast.viz.view import ViewSet, ViewWindow, page_data

MODELS = ["rnn-spl", "rnn", "zero-velocity"]


def _result(level: float) -> dict:
    return {"protocol": "amass-spl", "fps": 60.0, "per_frame": {"mpjpe": [level, level + 1.0, level + 2.0]}}


def _view(models: list[str]) -> ViewSet:
    skeleton = get_skeleton("h36m")
    rng = np.random.default_rng(0)
    pose = lambda t: rng.normal(size=(t, skeleton.num_joints, 3)).astype(np.float32)  # noqa: E731
    window = ViewWindow("walking", 0, pose(2), pose(3), {m: pose(3) for m in models})
    return ViewSet(skeleton, 25.0, [window], tuple(models), protocol="h36m-3d-256", data="test", units="mm")


@pytest.mark.parametrize("count", [1, 3, len(MODEL_COLORS) + 2])
def test_curves_renders_and_viewer_give_a_model_one_colour(count):
    models = [f"model {i}" for i in range(count)]
    curves = plot_error_curves({m: _result(i) for i, m in enumerate(models)}, metrics=("mpjpe",))
    from_curves = [to_hex(line.get_color()) for line in curves.axes[0].get_lines()]
    render = RenderStyle().track_colors([*models, GROUND_TRUTH])
    page = page_data(_view(models))["colors"]
    from_page = [shades[0] for shades in page["models"]]  # the left-limb shade is the full colour
    assert (
        from_curves
        == [render[m] for m in models]
        == from_page
        == [MODEL_COLORS[i % len(MODEL_COLORS)] for i in range(count)]
    )
    assert render[GROUND_TRUTH] == GROUND_TRUTH_COLOR == page["truth"][0]
    assert GROUND_TRUTH_COLOR not in MODEL_COLORS  # no model is drawn in the truth's colour


def test_the_ground_truth_takes_no_models_place():
    assert track_colors(["a", GROUND_TRUTH, "b"]) == {
        "a": MODEL_COLORS[0],
        GROUND_TRUTH: GROUND_TRUTH_COLOR,
        "b": MODEL_COLORS[1],
    }
    assert RenderStyle(colors={"a": "#000000"}).track_colors(["a", "b"]) == {"a": "#000000", "b": MODEL_COLORS[1]}


def test_side_shades_are_the_renders_tints():
    left, right, centre = side_shades("#1f77b4")
    assert left == "#1f77b4" and (right, centre) == (tint("#1f77b4", RIGHT), tint("#1f77b4", CENTRE))
    for side, shade in ((LEFT, left), (RIGHT, right), (CENTRE, centre)):
        np.testing.assert_allclose(_tint("#1f77b4", side), [int(shade[i : i + 2], 16) / 255 for i in (1, 3, 5)])
    # a right limb is lighter: 55 % of the way to white (hand-computed for 0x1f: 31 + 0.55 · 224 = 154.2)
    assert right[1:3] == f"{154:02x}"
