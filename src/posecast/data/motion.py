"""The in-memory motion clip every reader returns."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from posecast.errors import InputError

__all__ = ["CAPTURE_FPS", "Motion", "POSE_VALUES", "capture_fps_problem"]

#: what a motion's (T, J, 3) array holds: local axis-angle of every joint, or joint positions in metres
POSE_VALUES = ("expmap", "positions")

#: The frame rates (Hz) a motion file may claim. Capture systems record at 25-30 Hz (video and depth cameras)
#: up to a few thousand Hz (optical systems in their windowed high-speed modes); the datasets posecast reads
#: record at 25-250 Hz. A rate outside [1, 10000] Hz is a damaged field, not a capture: a ``mocap_framerate``
#: of 1e12 would make a 600-frame file last under a nanosecond and resample it to one frame.
CAPTURE_FPS = (1.0, 10_000.0)


def capture_fps_problem(fps: float) -> str | None:
    """Why ``fps`` cannot be a capture's frame rate (:data:`CAPTURE_FPS`), or None where it can be."""
    low, high = CAPTURE_FPS
    if np.isfinite(fps) and low <= fps <= high:
        return None
    return f"invalid frame rate {fps:g} Hz: capture systems record at {low:g}-{high:g} Hz"


@dataclass
class Motion:
    """One motion sequence in local axis-angle form (or, for the positions datasets, as joint positions).

    ``expmap``   (T, J, 3) float32: local axis-angle of EVERY joint of ``skeleton`` (joint 0 is the
                 root orientation; non-modelled joints are zero, i.e. the identity); where ``values`` is
                 ``"positions"``, the positions of every joint in metres instead (world frame, root kept).
    ``trans``    (T, 3) float32 root position / translation, or None where the source has none.
    ``fps``      frames per second of ``expmap``.
    ``skeleton`` skeleton name: ``"smpl"``, ``"h36m"`` or ``"cmu"`` (CMU has no preset yet).
    ``meta``     free-form facts about the source (subject, action, source file …); a store records
                 ``source_fps``, ``stride`` and ``source_frames`` where a reader says them (``store.SOURCE_FIELDS``).
    ``values``   what ``expmap`` holds, one of :data:`POSE_VALUES` (the store records it as ``pose_values``).
    """

    expmap: np.ndarray
    trans: np.ndarray | None
    fps: float
    skeleton: str
    meta: dict = field(default_factory=dict)
    values: str = "expmap"

    def __post_init__(self):
        self.expmap = np.ascontiguousarray(self.expmap, dtype=np.float32)
        where = self.meta.get("source", "motion")
        if self.values not in POSE_VALUES:
            raise ValueError(f"{where}: values must be one of {POSE_VALUES}, got {self.values!r}")
        if self.expmap.ndim != 3 or self.expmap.shape[-1] != 3:
            raise InputError(f"{where}: expmap must have shape (T, J, 3), got {self.expmap.shape}")
        if self.trans is not None:
            self.trans = np.ascontiguousarray(self.trans, dtype=np.float32)
            if self.trans.shape != (self.expmap.shape[0], 3):
                raise InputError(f"{where}: trans must have shape ({self.expmap.shape[0]}, 3), got {self.trans.shape}")
        self.fps = float(self.fps)

    @property
    def num_frames(self) -> int:
        return int(self.expmap.shape[0])

    @property
    def num_joints(self) -> int:
        return int(self.expmap.shape[1])

    def with_frames(self, expmap: np.ndarray, trans: np.ndarray | None, fps: float) -> Motion:
        """A copy with new frames (after resampling or slicing); ``meta`` is copied."""
        return replace(self, expmap=expmap, trans=trans, fps=fps, meta=dict(self.meta))
