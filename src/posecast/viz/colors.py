"""The one palette: a model keeps its colour in the report's curves (``viz.plots``), the PNG/GIF renders
(``viz.render``) and the viewer (``viz.view``), and the ground truth and the seed have colours of their own.

Models are coloured by their place in the list of models (the report's rows, the render's tracks, the
viewer's models, in the same order): the same list gives the same colours everywhere. Limbs are told
apart by shade: left limbs in the full colour, the centre and right limbs in lighter tints of it.
"""

from __future__ import annotations

from collections.abc import Sequence

from posecast.skeleton import CENTRE, LEFT, RIGHT

__all__ = [
    "MODEL_COLORS",
    "GROUND_TRUTH_COLOR",
    "SEED_COLOR",
    "GROUND_TRUTH",
    "FUTURE_ALPHA",
    "model_color",
    "track_colors",
    "tint",
    "side_shades",
]

#: the models' colours, in order (matplotlib's tab10 without its green, which is the ground truth's)
MODEL_COLORS = ("#1f77b4", "#ff7f0e", "#9467bd", "#d62728", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
GROUND_TRUTH_COLOR = "#2ca02c"
SEED_COLOR = "#262626"
#: the track label of the ground truth (render's tracks, the viewer's)
GROUND_TRUTH = "ground truth"
#: the opacity of one of a model's K futures, drawn under its best one (the renders and the viewer)
FUTURE_ALPHA = 0.12
#: how far each side's limbs are lightened towards white
_SIDE_TINT = {LEFT: 0.0, CENTRE: 0.3, RIGHT: 0.55}


def model_color(index: int) -> str:
    """The colour of the ``index``-th model (the palette repeats after its last colour)."""
    return MODEL_COLORS[index % len(MODEL_COLORS)]


def track_colors(labels: Sequence[str]) -> dict[str, str]:
    """``{label: colour}``: the ground truth (:data:`GROUND_TRUTH`) its own colour, every other label the next
    model colour, in order."""
    models = [label for label in labels if label != GROUND_TRUTH]
    return {label: model_color(models.index(label)) if label in models else GROUND_TRUTH_COLOR for label in labels}


def tint(color: str, side: int) -> str:
    """``color`` (``#rrggbb``) for a left limb, lighter tints of it for a centre and a right one."""
    rgb = [int(color[i : i + 2], 16) / 255 for i in (1, 3, 5)]
    return "#" + "".join(f"{round(255 * (c + (1.0 - c) * _SIDE_TINT[side])):02x}" for c in rgb)


def side_shades(color: str) -> tuple[str, str, str]:
    """``(left, right, centre)`` shades of ``color``, as the viewer takes them."""
    return tint(color, LEFT), tint(color, RIGHT), tint(color, CENTRE)
