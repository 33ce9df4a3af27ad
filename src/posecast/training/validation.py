"""The validation scores early stopping watches (SPEC §6), lower is better.

- AMASS-style stores: the sum over the first ``frames`` target frames of the mean joint-angle
  error, on one centred window per validation sequence (SPEC §5).
- H3.6M: the mean over actions, samples and the 25 target frames of Martinez's per-sample Euler
  error on the 8 SRNN windows per action of subject 5 (SPEC §5).

Windows and ground truth are gathered once; each call only runs the predictions.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from posecast.data.windows import SRNN_SEED_FRAMES, SRNN_TARGET_FRAMES, amass_validation_windows, srnn_windows
from posecast.errors import InputError
from posecast.metrics import euler_error_per_sample, per_frame_metrics
from posecast.rotations import expmap_to_rotmat, project_to_rotation

__all__ = ["make_validator", "Validator", "PredictFn"]

#: ``predict(seed_expmap (N, Ts, J, 3), num_frames) -> local rotmats (N, T, K, 3, 3)``
PredictFn = Callable[[torch.Tensor, int], torch.Tensor]


class Validator:
    """``validator(predict) -> float``: the score of a predictor on fixed validation windows."""

    def __init__(self, seed: torch.Tensor, target: torch.Tensor, *, kind: str, skeleton):
        self.seed, self.target, self.kind, self.skeleton = seed, target, kind, skeleton

    def __call__(self, predict: PredictFn) -> float:
        pred = predict(self.seed, self.target.shape[1]).to(torch.float64)
        if not torch.isfinite(pred).all():
            return float("nan")
        if self.kind == "joint_angle":
            per_frame = per_frame_metrics(pred, self.target, self.skeleton)["joint_angle"]  # (N, T)
            return float(per_frame.mean(0).sum())  # protocol: SPEC §4 — "until t" sums per-frame means
        full = self.skeleton.full_from_major(project_to_rotation(pred))  # protocol: SPEC §5 — others zero
        return float(euler_error_per_sample(full, self.target).mean())


def make_validator(store, *, protocol: str, seed_frames: int, frames: int) -> Validator:
    """The validator of ``protocol``'s dataset on the store's validation split."""
    if protocol.startswith("h36m"):
        return _srnn_validator(store)
    return _centre_validator(store, seed_frames=seed_frames, frames=frames)


def _centre_validator(store, *, seed_frames: int, frames: int) -> Validator:
    skeleton = store.skeleton_object()
    records = store.sequences("validation")
    window = seed_frames + frames
    keep, starts = amass_validation_windows([r.length for r in records], window=window)
    if len(keep) == 0:
        raise InputError(f"{store.path}: no validation sequence has the {window} frames a validation window needs")
    poses = torch.from_numpy(store.gather([records[i].id for i in keep], starts, window))  # (N, T, J, 3)
    target = expmap_to_rotmat(poses[:, seed_frames:, list(skeleton.major_joints)].double())  # (N, T, K, 3, 3)
    return Validator(poses[:, :seed_frames], target, kind="joint_angle", skeleton=skeleton)


def _srnn_validator(store) -> Validator:
    skeleton = store.skeleton_object()
    by_action: dict[str, dict[int, object]] = {}
    for record in store.sequences("validation"):
        by_action.setdefault(record.action, {})[int(record.subaction)] = record
    ids, starts = [], []
    for action in sorted(by_action):
        pair = by_action[action]
        if 1 not in pair or 2 not in pair:
            continue  # protocol: SPEC §5 needs both subactions; the development copy lacks a few files
        subactions, begin = srnn_windows(pair[1].length, pair[2].length)
        ids += [pair[int(s)].id for s in subactions]
        starts += begin.tolist()
    if not ids:
        raise InputError(f"{store.path}: no validation action has both subactions for the SRNN windows")
    window = SRNN_SEED_FRAMES + SRNN_TARGET_FRAMES
    poses = torch.from_numpy(store.gather(ids, np.asarray(starts), window))
    # protocol: SPEC §5 — the ground truth keeps all 32 joints (every triplet → rotmat → Euler).
    target = expmap_to_rotmat(poses[:, SRNN_SEED_FRAMES:].double())
    return Validator(poses[:, :SRNN_SEED_FRAMES], target, kind="srnn_euler", skeleton=skeleton)
