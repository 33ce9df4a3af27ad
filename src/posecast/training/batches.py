"""Training batches: random windows of a ``MotionStore``, as normalized network features.

A background thread may prepare the next batches while the current one trains; every batch
carries the sampler state *after* it was drawn, so a checkpoint stores the position of the
batches actually consumed, not of those waiting in the queue.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Sequence

import numpy as np
import torch

from posecast.data.features import pose_features
from posecast.data.normalization import Normalizer
from posecast.skeleton import Skeleton
from posecast.training.sampler import WindowSampler

__all__ = ["TrainBatches"]


class TrainBatches:
    """``next_batch() -> (seed (B, Ts, N), target (B, Tt, N))`` float32, normalized.

    ``record_ids``: the store records the sampler's sequence indices refer to. ``rows``: the part
    of every global batch this process trains on (DDP shards; all rows by default).
    ``prefetch``: batches prepared ahead in a thread (0 = on demand).
    ``cache``: compute the normalized features of every training sequence once and cut windows from
    them, instead of converting every batch (default: for ``xyz``, whose forward kinematics cost as
    much as a siMLPe step; its features are per frame, so a window of the cache is the window's
    features — quaternions, made sign-continuous per window, are never cached). A positions store's
    poses (``MotionStore.pose_values``) become ``xyz`` features through ``data.features.pose_features``.
    """

    def __init__(
        self,
        store,
        *,
        record_ids: Sequence[int],
        sampler: WindowSampler,
        skeleton: Skeleton,
        rep: str,
        normalizer: Normalizer,
        seed_frames: int,
        target_frames: int,
        rows: slice = slice(None),
        prefetch: int = 0,
        cache: bool | None = None,
    ):
        self.store, self.record_ids = store, np.asarray(record_ids, dtype=np.int64)
        self.sampler, self.skeleton, self.rep, self.normalizer = sampler, skeleton, rep, normalizer
        self.seed_frames, self.target_frames, self.rows, self.prefetch = seed_frames, target_frames, rows, prefetch
        if cache is None:
            cache = rep == "xyz"
        if cache and rep == "quat":
            raise ValueError("quaternion features are made sign-continuous per window and cannot be cached")
        self._cache = self._features_of_every_sequence() if cache else None
        self._state = sampler.state_dict()
        self._queue: queue.Queue | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def next_batch(self) -> tuple[torch.Tensor, torch.Tensor]:
        if self.prefetch <= 0:
            batch, self._state = self._draw()
            return batch
        if self._thread is None:
            self._start()
        item = self._queue.get()
        if isinstance(item, BaseException):
            raise item
        batch, self._state = item
        return batch

    def steps_per_epoch(self) -> int:
        """Batches in one epoch: one pass of the sampler over the training sequences (``WindowSampler``)."""
        return self.sampler.steps_per_epoch()

    def state_dict(self) -> dict:
        return self._state

    def load_state_dict(self, state: dict) -> None:
        self.close()
        self.sampler.load_state_dict(state)
        self._state = state

    def close(self) -> None:
        """Stop the prefetch thread (the sampler then stands after the last consumed batch)."""
        if self._thread is not None:
            self._stop.set()
            while self._thread.is_alive():
                try:
                    self._queue.get_nowait()
                except queue.Empty:
                    self._thread.join(0.01)
            self._thread = None
            self.sampler.load_state_dict(self._state)

    def _draw(self):
        seq, starts = self.sampler.next_batch()
        reverse = self.sampler.draw_reversed(len(seq))  # time-reversal augmentation (siMLPe), same stream
        state = self.sampler.state_dict()
        seq, starts, reverse = seq[self.rows], starts[self.rows], reverse[self.rows]
        window = self.seed_frames + self.target_frames
        flip = torch.from_numpy(np.flatnonzero(reverse))
        if self._cache is not None:
            features, first = self._cache
            rows = first[seq][:, None] + starts[:, None] + np.arange(window)  # (B, T) rows of the cache
            x = torch.from_numpy(features[rows])  # (B, T, N)
            if len(flip):
                x[flip] = x[flip].flip(1)  # per-frame features: reversing them is reversing the poses
        else:
            poses = torch.from_numpy(self.store.gather(self.record_ids[seq], starts, window))  # (B, T, J, 3)
            if len(flip):
                poses[flip] = poses[flip].flip(1)  # the whole window, seed and target, backwards in time
            x = self.normalizer.normalize(self._features(poses)).float()  # (B, T, N)
        return (x[:, : self.seed_frames].contiguous(), x[:, self.seed_frames :].contiguous()), state

    def _features_of_every_sequence(self) -> tuple[np.ndarray, np.ndarray]:
        """``(features (F, N) float32, first row of each record_ids entry (S,))``: normalized,
        one sequence after another.
        """
        parts, first, at = [], [], 0
        for record in self.record_ids:
            poses = torch.from_numpy(np.array(self.store.poses(int(record))))  # (T, J, 3), out of the read-only map
            parts.append(self.normalizer.normalize(self._features(poses[None]))[0].float().numpy())
            first.append(at)
            at += len(poses)
        return np.concatenate(parts), np.asarray(first, dtype=np.int64)

    def _features(self, poses: torch.Tensor) -> torch.Tensor:
        """A store's poses ``(B, T, J, 3)`` (exp-maps, or positions in metres) → features ``(B, T, N)``."""
        return pose_features(poses, self.skeleton, self.rep, values=self.store.pose_values)

    def _start(self) -> None:
        self._stop.clear()
        self._queue = queue.Queue(maxsize=self.prefetch)
        self._thread = threading.Thread(target=self._produce, name="posecast-batches", daemon=True)
        self._thread.start()

    def _produce(self) -> None:
        try:
            while not self._stop.is_set():
                item = self._draw()
                while not self._stop.is_set():
                    try:
                        self._queue.put(item, timeout=0.1)
                        break
                    except queue.Full:
                        continue
        except BaseException as err:  # surfaced to the consumer by next_batch
            self._queue.put(err)
