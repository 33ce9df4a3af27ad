"""Plots of evaluation results and skeleton renders (PNG strips, GIF/MP4 animations).

Submodules import matplotlib only when used: ``posecast.viz.plots``, ``posecast.viz.render``,
``posecast.viz.inputs`` (reading sequences and predictions for the ``render``/``export`` commands).
"""

__all__ = ["plots", "render", "inputs"]
