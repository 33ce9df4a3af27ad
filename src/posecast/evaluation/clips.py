"""What ``render`` and ``export`` draw or write: a :class:`~posecast.viz.inputs.Clip` of a motion file, of a
sample of a predictions file, or of a checkpoint's prediction of a protocol sample (or of a motion file's frames).

It sits in the evaluation layer because a checkpoint predicts here, on the windows a protocol picks.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from posecast.errors import InputError
from posecast.evaluation.protocols import default_protocol, get_protocol
from posecast.evaluation.samples import protocol_samples
from posecast.forecaster import Forecaster
from posecast.rotations import expmap_to_rotmat, project_to_rotation
from posecast.skeleton import SKELETON_NAMES
from posecast.viz.inputs import Clip, is_predictions_file, motion_clip, prediction_clip, read_motion_file

__all__ = ["load_clip", "checkpoint_clip"]


def load_clip(
    input: str | Path | None = None,
    *,
    checkpoint: str | Path | None = None,
    protocol: str | None = None,
    data: str | Path | None = None,
    sample: int = 0,
    skeleton: str | None = None,
    rep: str = "rotmat",
    fps: float | None = None,
    start: int = 0,
    frames: int | None = None,
    trans: bool = False,
) -> Clip:
    """The clip of ``input`` (a motion file, or a predictions ``.npz`` of ``skeleton``/``rep``), or with
    ``checkpoint`` its prediction (see :func:`checkpoint_clip`)."""
    if checkpoint is not None:
        return checkpoint_clip(checkpoint, protocol=protocol, data=data, sample=sample, motion_file=input, start=start)
    if input is None:
        raise InputError("render: give an INPUT file, or --checkpoint with --protocol and --data")
    if is_predictions_file(input):
        if skeleton is None:
            raise InputError(f"{input}: a predictions file needs --skeleton ({' or '.join(SKELETON_NAMES)})")
        return prediction_clip(input, skeleton=skeleton, rep=rep, sample=sample, fps=fps)
    return motion_clip(input, start=start, frames=frames, trans=trans)


def checkpoint_clip(
    checkpoint: str | Path,
    *,
    protocol: str | None = None,
    data: str | Path | None = None,
    sample: int = 0,
    motion_file: str | Path | None = None,
    start: int = 0,
) -> Clip:
    """A checkpoint's (or run folder's) prediction beside the ground truth: of sample ``sample`` of
    ``protocol`` (default: the skeleton's usual one) on ``data``, else of the frames of ``motion_file``
    from ``start`` (the protocol's seed and target lengths)."""
    forecaster = Forecaster.load(checkpoint)
    skel = forecaster.skeleton
    proto = get_protocol(protocol) if protocol else default_protocol(skel.name)
    if not proto.accepts_skeleton(skel.name):
        raise InputError(
            f"{checkpoint}: model skeleton {skel.name!r} does not match protocol {proto.name} ({proto.skeleton})"
        )
    if data is not None:
        samples = protocol_samples(data, proto)
        if not samples.scoring_skeleton().same_joints(skel):
            raise InputError(f"{data}: the data's skeleton has other joints than the model's {skel.name!r}")
        n = samples.seed.shape[0]
        if not 0 <= sample < n:
            raise InputError(f"{data}: --sample {sample} is outside the {n} samples of {proto.name}")
        seed, target = samples.seed[sample], samples.target[sample]  # (Ts, J, 3), (T, J, 3)
        source = f"{data} ({proto.name} sample {sample})"
    elif motion_file is not None:
        motion = read_motion_file(motion_file)
        if motion.skeleton != skel.name:
            raise InputError(f"{motion_file}: skeleton {motion.skeleton!r} does not match the model's {skel.name!r}")
        if abs(motion.fps - proto.fps) > 1e-6:
            raise InputError(f"{motion_file}: {motion.fps:g} fps, the model works at {proto.fps:g} fps")
        stop = start + proto.seed_frames + proto.target_frames
        if start < 0 or stop > motion.num_frames:
            raise InputError(f"{motion_file}: frames {start}..{stop} do not fit in the {motion.num_frames} frames")
        window = motion.expmap[start:stop]
        seed, target = window[: proto.seed_frames], window[proto.seed_frames :]
        source = str(motion_file)
    else:
        raise InputError("render --checkpoint: give --data (with --protocol) or an INPUT motion file")
    seed_t = torch.as_tensor(np.asarray(seed), dtype=torch.float32)[None]
    major = list(skel.major_joints)

    def as_modelled(expmap) -> torch.Tensor:
        # the joints the model predicts, the others (SMPL: the root) at rest, as in the prediction
        return skel.full_from_major(
            expmap_to_rotmat(torch.as_tensor(np.asarray(expmap)[:, major], dtype=torch.float64))
        )

    seed_rot, truth = as_modelled(seed), as_modelled(target)
    if forecaster.rep == "xyz":  # a positions model (siMLPe): its joints where it puts them, the rest as SPEC §7
        from posecast.viz.render import positions_from_rotations

        pred_mm = forecaster.predict_positions(seed_t, target.shape[0])[0].to(torch.float64)  # (T, P, 3)
        drawn = positions_from_rotations(truth, skel)  # (T, J, 3): the joints it does not predict
        drawn[:, list(skel.position_joints)] = pred_mm.numpy() / skel.mm_per_unit
        for joint, twin in skel.coinciding:
            drawn[:, joint] = drawn[:, twin]
        return Clip(
            skeleton=skel,
            fps=proto.fps,
            tracks={"ground truth": truth},
            seed=seed_rot,
            source=source,
            positions={"prediction": drawn},
        )
    pred = forecaster.predict(seed_t, target.shape[0])[0].to(torch.float64)  # (T, K, 3, 3)
    tracks = {"prediction": skel.full_from_major(project_to_rotation(pred)), "ground truth": truth}
    return Clip(skeleton=skel, fps=proto.fps, tracks=tracks, seed=seed_rot, source=source)
