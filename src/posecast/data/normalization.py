"""Per-channel normalization of the flat feature vector (docs/representations.md#normalization).

``mode="variance"``: ``(x − mean) / var`` — SPL divides by the *variance*, not the standard
deviation, a quirk its authors kept because it trained better on AMASS (the paper's setting).
``mode="std"``: ``(x − mean) / std``. ``mode="none"``: identity (QuaterNet).

Channels whose variance is below ``VARIANCE_FLOOR`` (1e-4) get scale 1. The protocol sets this for
H3.6M (whose exp-map release has constant zero channels); it is applied to every dataset since
it only touches near-constant channels, where dividing by a tiny number would blow noise up.
Statistics are population moments (ddof 0) over all training frames, accumulated in float64.
"""

from __future__ import annotations

import numpy as np
import torch

from posecast.data.features import feature_size, pose_features
from posecast.errors import InputError

__all__ = ["NORMALIZATION_MODES", "VARIANCE_FLOOR", "Normalizer", "fit_normalizer"]

NORMALIZATION_MODES = ("variance", "std", "none")
VARIANCE_FLOOR = 1e-4


class _Moments:
    """Running count / mean / M2 per channel, merged chunk by chunk (Chan et al.'s update)."""

    def __init__(self, channels: int):
        self.n = 0
        self.mean = np.zeros(channels, np.float64)
        self.m2 = np.zeros(channels, np.float64)

    def update(self, chunk: np.ndarray) -> None:
        """Fold a (N, C) chunk in."""
        m = chunk.shape[0]
        if m == 0:
            return
        chunk = chunk.astype(np.float64, copy=False)
        mean = chunk.mean(axis=0)
        m2 = ((chunk - mean) ** 2).sum(axis=0)
        delta = mean - self.mean
        total = self.n + m
        self.mean = self.mean + delta * (m / total)
        self.m2 = self.m2 + m2 + delta**2 * (self.n * m / total)
        self.n = total

    @property
    def variance(self) -> np.ndarray:
        return self.m2 / max(self.n, 1)


def _as_numpy(x) -> np.ndarray:
    if isinstance(x, torch.Tensor):
        return x.detach().cpu().numpy()
    return np.asarray(x)


class Normalizer:
    """``normalize(x) = (x − mean) / scale`` per channel (last axis); any leading shape, torch or numpy."""

    def __init__(self, mode: str = "variance", *, mean: np.ndarray | None = None, scale: np.ndarray | None = None):
        if mode not in NORMALIZATION_MODES:
            raise ValueError(f"unknown normalization mode {mode!r}; expected one of {NORMALIZATION_MODES}")
        self.mode = mode
        self.mean = None if mean is None else np.asarray(mean, np.float64)
        self.scale = None if scale is None else np.asarray(scale, np.float64)
        self._moments: _Moments | None = None

    @classmethod
    def identity(cls, channels: int) -> Normalizer:
        """A fitted no-op normalizer of ``channels`` values (parameter-free baselines)."""
        return cls("none", mean=np.zeros(channels), scale=np.ones(channels))

    # --- fitting -------------------------------------------------------------------------
    def fit(self, features, *, chunk_frames: int = 65536) -> Normalizer:
        """Statistics over all frames of ``features`` (..., C): array, memmap or tensor. Returns self."""
        flat = features.reshape(-1, features.shape[-1])
        self.reset(flat.shape[-1])
        for i in range(0, flat.shape[0], chunk_frames):  # chunks bound memory on a memmap
            self.update(flat[i : i + chunk_frames])
        return self.finalize()

    def reset(self, channels: int) -> None:
        """Start accumulating statistics over ``channels`` values a frame (see :meth:`update`)."""
        self._moments = _Moments(channels)

    def update(self, features) -> None:
        """Fold more frames (..., C) in, e.g. one training sequence at a time."""
        if self._moments is None:
            self.reset(features.shape[-1])
        self._moments.update(_as_numpy(features).reshape(-1, features.shape[-1]))

    def finalize(self) -> Normalizer:
        """Turn the accumulated moments into ``mean`` and ``scale``. Returns self."""
        if self._moments is None or self._moments.n == 0:
            raise ValueError("Normalizer.finalize: no frames were given")
        var = self._moments.variance
        channels = var.shape[0]
        if self.mode == "none":
            self.mean, self.scale = np.zeros(channels), np.ones(channels)
        else:
            # protocol: docs/representations.md#normalization — SPL divides by the variance; "std" is the
            # conventional choice.
            scale = var if self.mode == "variance" else np.sqrt(var)
            self.mean = self._moments.mean
            # protocol: docs/representations.md#normalization — near-constant channels get scale 1
            self.scale = np.where(var < VARIANCE_FLOOR, 1.0, scale)
        self._moments = None
        return self

    # --- applying ------------------------------------------------------------------------
    def _stats(self, like):
        if self.mean is None or self.scale is None:
            raise RuntimeError("Normalizer is not fitted; call fit() or load a state_dict")
        if like.shape[-1] != self.mean.shape[0]:
            raise ValueError(f"Normalizer has {self.mean.shape[0]} channels, input has {like.shape[-1]}")
        if isinstance(like, torch.Tensor):
            dtype = like.dtype if like.is_floating_point() else torch.float32
            return (
                torch.as_tensor(self.mean, dtype=dtype, device=like.device),
                torch.as_tensor(self.scale, dtype=dtype, device=like.device),
            )
        dtype = like.dtype if np.issubdtype(like.dtype, np.floating) else np.float32
        return self.mean.astype(dtype), self.scale.astype(dtype)

    def normalize(self, x):
        """(..., C) → (x − mean) / scale, same type, dtype and device as ``x``."""
        mean, scale = self._stats(x)
        return (x - mean) / scale

    def denormalize(self, x):
        """Inverse of :meth:`normalize`: x · scale + mean."""
        mean, scale = self._stats(x)
        return x * scale + mean

    # --- saving --------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """``{"mode", "mean", "scale"}`` with float64 tensors, saved with the model."""
        if self.mean is None:
            raise RuntimeError("Normalizer is not fitted")
        return {
            "mode": self.mode,
            "mean": torch.from_numpy(self.mean.copy()),
            "scale": torch.from_numpy(self.scale.copy()),
        }

    @classmethod
    def from_state_dict(cls, state: dict) -> Normalizer:
        return cls(state["mode"], mean=_as_numpy(state["mean"]), scale=_as_numpy(state["scale"]))

    @property
    def num_channels(self) -> int | None:
        return None if self.mean is None else int(self.mean.shape[0])

    def __repr__(self) -> str:
        return f"Normalizer(mode={self.mode!r}, channels={self.num_channels})"


def fit_normalizer(
    store, *, rep: str, mode: str = "variance", split: str = "train", skeleton=None, records=None
) -> Normalizer:
    """Fit a :class:`Normalizer` on the features of every ``split`` sequence of a ``MotionStore``
    (or of ``records``, the training sequences a protocol picks).

    One sequence at a time (features of a whole sequence, so quaternions are sign-continuous
    within it); ``skeleton`` defaults to the store's. A positions store (``MotionStore.holds_positions``)
    gives ``xyz`` features only (:func:`~posecast.data.features.pose_features`).
    """
    if not (store.holds_positions and rep == "xyz"):  # positions give xyz features, and nothing else
        store.require_expmap(f"the normalizer's {rep} features")
    skel = skeleton if skeleton is not None else store.skeleton_object()
    normalizer = Normalizer(mode)
    normalizer.reset(feature_size(skel, rep))
    records = store.sequences(split) if records is None else records
    if not records:
        raise InputError(f"{store.path}: the store has no {split} sequence to fit the normalizer on")
    for record in records:
        poses = torch.from_numpy(np.array(store.poses(record)))  # (T, J, 3), copied out of the read-only map
        normalizer.update(pose_features(poses[None], skel, rep, values=store.pose_values))
    return normalizer.finalize()
