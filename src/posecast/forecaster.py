"""A trained model packaged for use: network + normalizer + skeleton + representation.

Arrays in, arrays out: a numpy seed gives numpy predictions, a torch seed torch tensors (on the seed's
device). ``Forecaster.load(path)`` rebuilds everything from one checkpoint file (a training checkpoint of
``RUN/checkpoints/`` or a file written by :meth:`Forecaster.save`); nothing else is read.

Checkpoint fields used here: ``"forecaster"`` = ``{"model_config": dict, "skeleton": str,
"representation": str, "normalizer": Normalizer.state_dict(), "meta": dict}`` (plus
``"skeleton_spec"``, the :meth:`Skeleton.to_dict` form, for a skeleton that is no preset, e.g. a
BVH store's) and ``"model"`` = the network's state dict. Training checkpoints carry more (``"config"``, ``"train"``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch
from torch import nn

from posecast.data.features import features_to_positions, from_features, positions_to_features, to_features
from posecast.data.normalization import Normalizer
from posecast.data.rows import rows_to_expmap_joints
from posecast.errors import InputError
from posecast.fileio import load_torch_file, save_torch_file
from posecast.metrics import complete_positions
from posecast.models import ModelConfig, MotionModel, build_model, check_finite_weights
from posecast.models.config import model_config as read_model_config
from posecast.rotations import project_to_rotation
from posecast.runs import RunFolder
from posecast.skeleton import SKELETON_NAMES, Skeleton, resolve_skeleton

__all__ = ["Forecaster", "FORECASTER_FORMAT"]

FORECASTER_FORMAT = "posecast-checkpoint-1"

#: what :meth:`Forecaster.predict_positions` returns: every joint of the skeleton, or the predicted ones
POSITION_JOINTS = ("all", "predicted")


def _like(result: torch.Tensor, seed) -> torch.Tensor | np.ndarray:
    """The result in the seed's kind: numpy for a numpy seed, else the tensor."""
    return result.cpu().numpy() if isinstance(seed, np.ndarray) else result


class Forecaster(nn.Module):
    """Predict future poses from a seed of exp-maps, in the units and joints of the dataset.

    ``meta`` holds free-form facts about the model (dataset, fps, preset) for reports.
    """

    def __init__(
        self,
        model: MotionModel,
        *,
        model_config: ModelConfig,
        skeleton: Skeleton | str,
        rep: str,
        normalizer: Normalizer,
        meta: dict | None = None,
    ):
        super().__init__()
        self.model = model
        self.model_config = model_config
        self.skeleton = resolve_skeleton(skeleton)
        self.rep = rep
        self.normalizer = normalizer
        self.meta = dict(meta or {})

    # --- prediction ------------------------------------------------------------------------
    def predict_features(self, seed_expmap, num_frames: int, *, batch_size: int = 256) -> torch.Tensor | np.ndarray:
        """Seed exp-maps (N, Ts, J, 3) of every joint → (N, num_frames, K·D) raw features in ``rep``, un-normalized.

        The seed may also be flat rows (N, Ts, J·3) of exp-maps, or the dataset's raw rows (N, Ts, 3 + 3J):
        Martinez's 99 H3.6M columns, the CMU 117 (the root position, columns 0–2, is dropped). The network
        runs on its own device in batches of ``batch_size``; the result is on the seed's device (numpy for
        a numpy seed).
        """
        return _like(self._features(seed_expmap, num_frames, batch_size), seed_expmap)

    @torch.no_grad()
    def _features(self, seed_expmap, num_frames: int, batch_size: int) -> torch.Tensor:
        seed_expmap = torch.as_tensor(seed_expmap)
        if seed_expmap.dim() == 3:  # flat rows
            seed_expmap = rows_to_expmap_joints(seed_expmap, skeleton=self.skeleton, name="seed")
        if seed_expmap.dim() != 4 or seed_expmap.shape[-2:] != (self.skeleton.num_joints, 3):
            raise InputError(
                f"seed must be (N, T, {self.skeleton.num_joints}, 3) exp-maps of skeleton "
                f"{self.skeleton.name!r}, got {tuple(seed_expmap.shape)}"
            )
        was_training = self.model.training
        self.model.eval()
        device = self.device
        try:
            parts = []
            for begin in range(0, seed_expmap.shape[0], batch_size):
                chunk = seed_expmap[begin : begin + batch_size].to(device=device, dtype=torch.float32)
                seed = self.normalizer.normalize(to_features(chunk, self.skeleton, self.rep))  # (B, Ts, K·D)
                pred = self.model.predict(seed, num_frames)  # (B, T, K·D), normalized
                parts.append(self.normalizer.denormalize(pred))
        finally:
            self.model.train(was_training)
        if not parts:
            return seed_expmap.new_zeros(0, num_frames, self.model.feature_size, dtype=torch.float32)
        return torch.cat(parts).to(seed_expmap.device)  # the result follows the input's device

    def predict(
        self, seed_expmap, num_frames: int, *, batch_size: int = 256, project: bool = False
    ) -> torch.Tensor | np.ndarray:
        """Seed exp-maps (N, Ts, J, 3) (or rows, see :meth:`predict_features`) → local rotation matrices
        (N, num_frames, K, 3, 3) of the major joints (``skeleton.major_joints``), un-normalized.

        Quaternions are normalized; rotation matrices are returned as predicted (the metrics project
        them), or with ``project=True`` projected to the nearest rotations, as the metrics see them.
        """
        if self.rep == "xyz":
            raise InputError("this model predicts positions (representation xyz): use predict_positions")
        features = self._features(seed_expmap, num_frames, batch_size)
        rotations = from_features(features, self.skeleton, self.rep)
        return _like(project_to_rotation(rotations) if project else rotations, seed_expmap)

    def predict_positions(
        self, seed_expmap, num_frames: int, *, batch_size: int = 256, joints: str = "all"
    ) -> torch.Tensor | np.ndarray:
        """Seed exp-maps (N, Ts, J, 3) → positions in mm, root at the origin: a positions model's output, or
        forward kinematics of a rotation model's (docs/protocols/mpjpe.md#positions).

        ``joints="all"``: (N, num_frames, J, 3), every joint of the skeleton as the 3D protocols score it
        (H3.6M 32, CMU 38): the joints a positions model does not predict at their rest positions (the
        root's children move with the root rotation alone, which is removed) and each twin copied from its
        joint (:func:`~posecast.metrics.complete_positions`); ``"predicted"``: (N, num_frames, P, 3), the
        ``skeleton.position_joints`` alone (H3.6M 22, CMU 25).
        """
        if joints not in POSITION_JOINTS:
            raise InputError(f"joints must be one of {', '.join(POSITION_JOINTS)}, got {joints!r}")
        features, skel = self._features(seed_expmap, num_frames, batch_size), self.skeleton
        if joints == "predicted":
            return _like(features_to_positions(features, skel, self.rep), seed_expmap)
        if self.rep != "xyz":  # forward kinematics gives every joint (docs/protocols/mpjpe.md#positions)
            local = skel.full_from_major(from_features(features, skel, self.rep).to(torch.float64))
            return _like(skel.positions_mm(local), seed_expmap)
        # the joints a positions model leaves out hang from the root alone: at rest once its rotation is removed
        rest = skel.positions_mm(torch.eye(3, dtype=torch.float64).expand(skel.num_joints, 3, 3))
        predicted = features_to_positions(features, skel, self.rep)
        full = complete_positions(predicted, rest.to(predicted).expand(*predicted.shape[:-2], -1, -1), skel)
        return _like(full, seed_expmap)

    @torch.no_grad()
    def sample_positions(
        self,
        seed_positions,
        num_frames: int,
        num_samples: int,
        *,
        generator: torch.Generator | None = None,
        batch_size: int | None = None,
    ) -> torch.Tensor | np.ndarray:
        """K futures of joint positions: the seed's positions (N, Ts, J, 3) in metres of every joint of the skeleton
        (a positions store's, world frame) → (N, K, num_frames, P, 3) root-relative metres of the position joints
        (the root subtracted and dropped: ``data.features.positions_to_features``), the stochastic protocols' poses.

        Each batch of ``batch_size`` windows (default: about 128 rows B·K) is one ``model.sample`` pass drawing
        all K; the noise comes from ``generator`` alone (a fixed state gives the same futures). A deterministic
        model gives its one prediction, K = 1. The result is on the seed's device (numpy for a numpy seed).
        """
        if self.rep != "xyz":
            raise InputError(
                f"this model predicts {self.rep} rotations; futures of joint positions need a positions (xyz) model"
            )
        seed = torch.as_tensor(seed_positions)
        if seed.dim() != 4 or seed.shape[-2:] != (self.skeleton.num_joints, 3):
            raise InputError(
                f"seed must be (N, T, {self.skeleton.num_joints}, 3) joint positions of skeleton "
                f"{self.skeleton.name!r}, got {tuple(seed.shape)}"
            )
        batch = batch_size or max(1, 128 // max(1, num_samples))
        was_training = self.model.training
        self.model.eval()
        device, parts = self.device, []
        try:
            for begin in range(0, seed.shape[0], batch):
                chunk = seed[begin : begin + batch].to(device=device, dtype=torch.float32)
                features = self.normalizer.normalize(positions_to_features(chunk, self.skeleton))  # (B, Ts, P·3)
                futures = self.model.sample(features, num_frames, num_samples, generator=generator)  # (B, K, T, P·3)
                expected = (chunk.shape[0], num_frames, self.model.feature_size)
                if (
                    futures.dim() != 4
                    or (futures.shape[0], *futures.shape[2:]) != expected
                    or futures.shape[1]
                    not in (
                        1,
                        num_samples,
                    )
                ):
                    raise InputError(
                        f"{type(self.model).__name__}.sample gave {tuple(futures.shape)}, not ({expected[0]}, "
                        f"{num_samples} or 1, {num_frames}, {expected[2]})"
                    )
                parts.append(self.normalizer.denormalize(futures))
        finally:
            self.model.train(was_training)
        if not parts:
            return _like(
                seed.new_zeros(0, num_samples, num_frames, self.model.num_joints, 3, dtype=torch.float32), seed
            )
        result = torch.cat(parts).unflatten(-1, (-1, 3)).to(seed.device)  # (N, K, T, P, 3)
        return _like(result, seed_positions)

    @property
    def device(self) -> torch.device:
        tensor = next(self.model.parameters(), None)
        return tensor.device if tensor is not None else torch.device("cpu")

    # --- files -----------------------------------------------------------------------------
    def payload(self) -> dict:
        """The checkpoint section that rebuilds this forecaster (weights go under ``"model"``)."""
        payload = {
            "model_config": self.model_config.to_dict(),
            "skeleton": self.skeleton.name,
            "representation": self.rep,
            "normalizer": self.normalizer.state_dict(),
            "meta": dict(self.meta),
        }
        if self.skeleton.name not in SKELETON_NAMES:
            payload["skeleton_spec"] = self.skeleton.to_dict()  # no preset to look it up by name
        return payload

    def save(self, path: str | os.PathLike, *, extra: dict | None = None) -> Path:
        """Write an atomic checkpoint that :meth:`load` reads; ``extra`` keys are stored beside it."""
        ckpt = {"format": FORECASTER_FORMAT, **(extra or {}), "forecaster": self.payload()}
        return save_torch_file(path, {**ckpt, "model": self.model.state_dict()})

    @classmethod
    def load(cls, path: str | os.PathLike, *, map_location: str | torch.device = "cpu") -> Forecaster:
        """Rebuild a forecaster from a checkpoint file alone."""
        path = Path(path)
        if path.is_dir():
            path = RunFolder(path).best_or_last()
        ckpt = load_torch_file(path, what="checkpoint", format=FORECASTER_FORMAT, map_location=map_location)
        return cls.from_checkpoint(ckpt, source=str(path))

    @classmethod
    def from_checkpoint(cls, ckpt: dict, *, source: str = "checkpoint") -> Forecaster:
        if not isinstance(ckpt, dict) or "forecaster" not in ckpt or "model" not in ckpt:
            raise InputError(f"{source}: not a posecast checkpoint (no 'forecaster' and 'model' entries)")
        info = ckpt["forecaster"]
        try:  # a damaged file: missing or mistyped entries, weights of other shapes than its config builds
            model_config = read_model_config(info["model_config"])  # the flat layout of earlier versions too
            skeleton = resolve_skeleton(info.get("skeleton_spec") or info["skeleton"])
            if (
                len(set(skeleton.joint_names)) != len(skeleton.joint_names)
                or not torch.isfinite(torch.as_tensor(skeleton.offsets)).all()
            ):
                raise InputError("its skeleton repeats a joint name or has non-finite offsets")
            model = build_model(model_config, skeleton=skeleton, rep=info["representation"])
            model.load_state_dict(ckpt["model"])
            normalizer = Normalizer.from_state_dict(info["normalizer"])
            if normalizer.num_channels not in (None, model.feature_size):
                raise InputError(
                    f"normalizer of {normalizer.num_channels} channels, the model has {model.feature_size}"
                )
        except InputError as err:
            raise InputError(f"{source}: {err}") from None
        except (KeyError, TypeError, ValueError, RuntimeError, AttributeError, IndexError) as err:
            detail = " ".join(str(err).split())[:300]
            raise InputError(f"{source}: damaged checkpoint ({type(err).__name__}: {detail})") from None
        check_finite_weights(model, source=source)
        model.eval()
        return cls(
            model,
            model_config=model_config,
            skeleton=skeleton,
            rep=info["representation"],
            normalizer=normalizer,
            meta=info.get("meta", {}),
        )
