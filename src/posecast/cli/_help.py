"""Help texts that name skeletons, datasets or frame rates, built from the registries (never a hand list)."""

from __future__ import annotations

__all__ = ["motion_file_help", "predictions_fps_help", "raw_rows_help"]


def motion_file_help() -> str:
    """``a motion file of a registered dataset (amass: 66, ... values a frame (npz key 'poses'); bvh: ...)``."""
    from posecast.data.datasets import get_dataset, list_datasets  # here: only the help that shows them reads them

    layouts = [
        f"{name}: {get_dataset(name).describe_layouts()}" for name in list_datasets() if get_dataset(name).layouts
    ]
    return f"a motion file of a registered dataset ({'; '.join(layouts)})"


def predictions_fps_help() -> str:
    """``frame rate of a predictions file (default: its skeleton's dataset rate, smpl 60, h36m 25, cmu 60)``."""
    from posecast.data.datasets import dataset_fps  # here: only the help that shows them reads them
    from posecast.skeleton import SKELETON_NAMES

    rates = ", ".join(f"{name} {dataset_fps(name):g}" for name in SKELETON_NAMES if dataset_fps(name) is not None)
    return f"frame rate of a predictions file (default: its skeleton's dataset rate, {rates})"


def raw_rows_help() -> str:
    """``h36m 99, cmu 117, ...``: the raw exp-map rows (root position + every joint) of each preset skeleton."""
    from posecast.skeleton import SKELETON_NAMES, get_skeleton  # here: only the help that shows them reads them

    return ", ".join(f"{name} {3 + 3 * get_skeleton(name).num_joints}" for name in SKELETON_NAMES)
