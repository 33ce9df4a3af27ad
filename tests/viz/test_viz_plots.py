"""PCK and error-versus-horizon plots from a made-up evaluation result."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.image import imread

from posecast.errors import InputError
from posecast.metrics import auc_threshold_count
from posecast.viz.plots import load_result, pck_until, plot_error_curves, plot_pck, save_figure

THRESHOLDS = [0.001, 0.005, 0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3]


def made_up_result(frames: int = 24, *, offset: float = 0.0) -> dict:
    t = np.arange(1, frames + 1)
    return {
        "protocol": "amass-spl",
        "n_samples": 10,
        "fps": 60.0,
        "per_frame": {
            "euler": (0.1 * t + offset).tolist(),
            "joint_angle": (0.02 * t + offset).tolist(),
            "positional": (0.01 * t + offset).tolist(),
            "pck": {str(r): np.clip(r * 10 / t - offset, 0, 1).tolist() for r in THRESHOLDS},
        },
        "until": {"6": {}},
    }


def test_pck_until_is_the_mean_over_the_first_t_frames():
    result = made_up_result()
    rho, pck = pck_until(result, 6)
    np.testing.assert_allclose(rho, THRESHOLDS)
    expected = [np.mean(result["per_frame"]["pck"][str(r)][:6]) for r in THRESHOLDS]
    np.testing.assert_allclose(pck, expected)
    with pytest.raises(InputError, match="outside"):
        pck_until(result, 25)


def test_threshold_count_follows_spec():
    assert [auc_threshold_count(t) for t in (3, 6, 12, 18, 24)] == [6, 7, 8, 9, 9]


def test_pck_plot_panels_lines_and_png(tmp_path):
    path = tmp_path / "run.json"
    path.write_text(json.dumps(made_up_result()))
    fig = plot_pck({"rnn": path, "rnn-spl": made_up_result(offset=0.05)}, dpi=50)
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == ["100 ms", "200 ms", "300 ms", "400 ms"]
    assert all(len(ax.get_lines()) == 2 for ax in axes)
    # 100 ms at 60 fps = 6 frames → the first 7 thresholds (Fig. 8 stops short horizons early).
    assert [len(ax.get_lines()[0].get_xdata()) for ax in axes] == [7, 8, 9, 9]
    out = save_figure(fig, tmp_path / "pck.png")
    image = imread(out)
    width, height = fig.get_size_inches() * 50
    assert image.shape[:2] == (round(height), round(width))


def test_error_curves_in_ms_and_cumulative():
    fig = plot_error_curves({"a": made_up_result()}, metrics=("joint_angle",), cumulative=True)
    line = fig.axes[0].get_lines()[0]
    np.testing.assert_allclose(line.get_xdata()[[0, -1]], [1000 / 60, 400])
    assert line.get_ydata()[-1] == pytest.approx(sum(0.02 * t for t in range(1, 25)))
    fig = plot_error_curves({"a": made_up_result()}, fps=25)
    assert len(fig.axes) == 3 and fig.axes[0].get_lines()[0].get_xdata()[0] == pytest.approx(40)


def test_bad_results(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        load_result(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="bad.json:1: not valid JSON"):
        load_result(bad)
    with pytest.raises(InputError, match="per_frame"):
        load_result({"protocol": "amass-spl"})
    no_rate = {key: value for key, value in made_up_result().items() if key != "fps"}
    with pytest.raises(InputError, match="states no fps"):
        plot_pck({"x": no_rate})
