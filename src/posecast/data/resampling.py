"""Change the frame rate of a motion: striding for integer ratios, slerp otherwise.

AMASS is recorded at 60–250 Hz; the SPL protocol works at 60 fps (docs/datasets.md#amass). Most sources are an
integer multiple of 60 (120 Hz: keep every 2nd frame), and frame rates stored as e.g. 120.00005
count as integer (ratio within ``INTEGER_TOLERANCE``). Other ratios (100 Hz, 59.94 Hz) are
interpolated: rotations by spherical linear interpolation between the two neighbouring source
frames, translations linearly.
"""

from __future__ import annotations

import numpy as np

from posecast.data.motion import Motion

__all__ = ["INTEGER_TOLERANCE", "integer_stride", "resample_times", "slerp_expmap", "resample_motion"]

INTEGER_TOLERANCE = 1e-3


def integer_stride(src_fps: float, dst_fps: float) -> int | None:
    """The stride ``r`` when ``src_fps / dst_fps`` is within 1e-3 of an integer ≥ 1, else None."""
    if src_fps <= 0 or dst_fps <= 0:
        raise ValueError(f"frame rates must be positive, got {src_fps} and {dst_fps}")
    ratio = src_fps / dst_fps
    stride = round(ratio)
    return int(stride) if stride >= 1 and abs(ratio - stride) <= INTEGER_TOLERANCE else None


def resample_times(num_frames: int, *, src_fps: float, dst_fps: float) -> np.ndarray:
    """Fractional source-frame positions (T',) float64 of the output frames ``k / dst_fps``.

    Output frames cover the source span ``[0, (T-1)/src_fps]``; the first output frame is source
    frame 0.
    """
    duration = (num_frames - 1) / src_fps
    count = int(np.floor(duration * dst_fps + 1e-9)) + 1
    return np.arange(count, dtype=np.float64) * (src_fps / dst_fps)


def slerp_expmap(expmap: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Spherical interpolation of (T, J, 3) axis-angle frames at fractional frame ``positions`` (T',).

    Each output frame blends source frames ``i = floor(p)`` and ``i + 1`` with weight ``p − i``:
    ``r = r_i ∘ exp(w · log(r_i⁻¹ ∘ r_{i+1}))``, i.e. slerp along the shortest arc. roma's
    ``unitquat_slerp`` shares one grid of steps across the whole batch, while here every frame has
    its own weight, so the same formula is written with roma's rotvec composition instead.
    Returns (T', J, 3) float32 with angles in [0, π].
    """
    import torch  # here, as roma below: reading and striding need neither (`prepare --help` starts without torch)

    t = expmap.shape[0]
    lo = np.clip(np.floor(positions).astype(np.int64), 0, max(t - 2, 0))
    hi = np.minimum(lo + 1, t - 1)
    weight = torch.from_numpy(np.clip(positions - lo, 0.0, 1.0))[:, None, None]  # (T', 1, 1)
    source = torch.from_numpy(np.ascontiguousarray(expmap, dtype=np.float64))
    r0, r1 = source[lo], source[hi]  # (T', J, 3)
    import roma  # here: its import costs about a second (torch._dynamo)

    delta = roma.rotvec_composition([roma.rotvec_inverse(r0), r1])  # angle ≤ π: the shortest arc
    out = roma.rotvec_composition([r0, weight * delta])
    return out.to(torch.float32).numpy()


def _lerp(values: np.ndarray, positions: np.ndarray) -> np.ndarray:
    t = values.shape[0]
    lo = np.clip(np.floor(positions).astype(np.int64), 0, max(t - 2, 0))
    hi = np.minimum(lo + 1, t - 1)
    w = np.clip(positions - lo, 0.0, 1.0)[:, None]
    return ((1.0 - w) * values[lo] + w * values[hi]).astype(np.float32)


def resample_motion(motion: Motion, fps: float) -> Motion:
    """``motion`` at ``fps``: ``x[::r]`` for an integer ratio r (raw values kept), else slerp/lerp.

    ``meta["resampling"]`` records which of the two was used, ``meta["stride"]`` the source frames a kept
    frame stands for (a stride of an earlier stride multiplies it; None once frames are interpolated) and
    ``meta["source_frames"]`` the frame count before the first resampling (the store records both).
    """
    stride = integer_stride(motion.fps, fps)
    if stride is not None:
        expmap = motion.expmap[::stride]
        trans = None if motion.trans is None else motion.trans[::stride]
        out = motion.with_frames(
            np.ascontiguousarray(expmap), None if trans is None else np.ascontiguousarray(trans), fps
        )
        out.meta["resampling"] = f"stride {stride}"
        out.meta["source_frames"] = motion.meta.get("source_frames", motion.num_frames)
        earlier = motion.meta.get("stride", 1)
        out.meta["stride"] = None if earlier is None else earlier * stride
        return out
    positions = resample_times(motion.num_frames, src_fps=motion.fps, dst_fps=fps)
    expmap = slerp_expmap(motion.expmap, positions)
    trans = None if motion.trans is None else _lerp(motion.trans, positions)
    out = motion.with_frames(expmap, trans, fps)
    out.meta["resampling"] = f"slerp {motion.fps:g}->{fps:g}"
    out.meta["source_frames"] = motion.meta.get("source_frames", motion.num_frames)
    out.meta["stride"] = None  # interpolated: no source frame is kept as it was
    return out
