"""The evaluation windows of each protocol, built from a prepared store or a raw H3.6M folder."""

from __future__ import annotations

import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from posecast.data.formats.h36m import H36M_ACTIONS, read_h36m
from posecast.data.store import MotionStore
from posecast.data.synthetic import write_synthetic_store
from posecast.data.windows import _SRNN_FIRST, _SRNN_MARGIN, AMASS_WINDOW, amass_test_windows, srnn_windows
from posecast.errors import InputError
from posecast.evaluation.protocols import Protocol, get_protocol
from posecast.skeleton import Skeleton, get_skeleton

__all__ = ["ProtocolSamples", "protocol_samples", "open_data", "synthetic_store", "SYNTHETIC"]


@dataclass(frozen=True)
class ProtocolSamples:
    """Seed and target windows of a protocol, local exp-maps of every skeleton joint.

    ``seed`` (N, Ts, J, 3), ``target`` (N, Tt, J, 3); ``actions`` (N,) names or None;
    ``skipped``: actions left out because files were missing (each named in a warning);
    ``skeleton``: the skeleton the windows are scored on (the protocol's preset, or the store's own).
    """

    protocol: Protocol
    seed: np.ndarray
    target: np.ndarray
    actions: np.ndarray | None
    skipped: tuple[str, ...] = ()
    skeleton: Skeleton | None = None

    def scoring_skeleton(self) -> Skeleton:
        """The skeleton to score with: the samples' own, else the protocol's preset."""
        return self.skeleton if self.skeleton is not None else get_skeleton(self.protocol.skeleton)


#: ``--data synthetic`` means the built-in generator's default data set (no download).
SYNTHETIC = "synthetic"


def open_data(path: str | Path) -> MotionStore | Path:
    """A prepared store if ``path`` holds ``index.json``, the built-in synthetic store for
    ``"synthetic"``, else the raw folder itself."""
    if str(path) == SYNTHETIC and not Path(path).exists():
        return synthetic_store()
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such data folder")
    if (path / "index.json").is_file():
        return MotionStore.open(path)
    return path


def synthetic_store(*, seed: int = 0) -> MotionStore:
    """The default synthetic data set (40 SMPL sequences at 60 fps), written once into a temporary folder."""
    folder = Path(tempfile.gettempdir()) / f"posecast-synthetic-{seed}"
    if not (folder / "index.json").is_file():
        write_synthetic_store(folder, seed=seed)
    return MotionStore.open(folder)


def protocol_samples(data, protocol: str | Protocol, *, target_frames: int | None = None) -> ProtocolSamples:
    """All evaluation windows of ``protocol`` from ``data`` (a store, a store folder or a raw H3.6M folder)."""
    proto = get_protocol(protocol) if isinstance(protocol, str) else protocol
    data = open_data(data) if isinstance(data, (str, Path)) else data
    target_frames = proto.target_frames if target_frames is None else int(target_frames)
    # amass-spl / bvh-spl windows are 180 frames (120 seed + at most 60 target); Martinez's SRNN
    # draws keep 150 frames clear after the start (50 seed + at most 100 target).
    most = AMASS_WINDOW - proto.seed_frames if not proto.is_h36m else _SRNN_MARGIN - proto.seed_frames
    if not 1 <= target_frames <= most:
        raise InputError(f"--target-frames must lie in 1..{most} for protocol {proto.name}, got {target_frames}")
    if proto.is_h36m:
        return _h36m_samples(data, proto, target_frames)
    if not isinstance(data, MotionStore):
        raise InputError(f"{data}: the {proto.name} protocol needs a prepared store (run `posecast prepare amass` first)")
    if not proto.accepts_skeleton(data.skeleton):
        raise InputError(f"{data.path}: store skeleton {data.skeleton!r} does not match protocol {proto.name} ({proto.skeleton})"
                         + ("; score a store with its own skeleton with --protocol bvh-spl" if "skeleton_spec" in data.index else ""))
    if proto.uses_data_skeleton and abs(data.fps - proto.fps) > 1e-6:
        raise InputError(f"{data.path}: the {proto.name} windows are {proto.fps:g} fps frames, the store is at {data.fps:g} fps "
                         f"(prepare it with --fps {proto.fps:g})")  # fmt: skip
    records = data.sequences("test")
    if not records:
        raise InputError(f"{data.path}: the store has no test sequences")
    lengths = np.array([r.length for r in records])
    # protocol: SPEC §5 — windows of seed + 60 frames (180) with stride 120 over every test sequence.
    local, starts = amass_test_windows(lengths)
    ids = np.array([r.id for r in records])[local]
    window = data.gather(ids, starts, proto.seed_frames + target_frames)
    seed, target = window[:, : proto.seed_frames], window[:, proto.seed_frames :]
    return ProtocolSamples(proto, seed, target, None, skeleton=data.skeleton_object())


def _h36m_sequences(data, action: str) -> tuple[dict[int, np.ndarray], list[str]]:
    """Subject 5's subactions 1 and 2 of ``action`` at 25 fps, (T, 32, 3) each, and what is missing."""
    found, missing = {}, []
    for sub in (1, 2):
        if isinstance(data, MotionStore):
            recs = [r for r in data.records if str(r.subject) in ("5", "S5") and r.action == action and r.subaction == sub]
            if recs:
                found[sub] = np.asarray(data.poses(recs[0]))
            else:
                missing.append(f"{data.path}: S5/{action}_{sub}")
        else:
            files = [data / "S5" / f"{action}_{sub}{ext}" for ext in (".txt", ".npz")]
            path = next((f for f in files if f.is_file()), None)
            if path is None:
                missing.append(f"{data / 'S5' / action}_{sub}.txt (or .npz)")
            else:
                found[sub] = read_h36m(path).expmap  # 25 fps, protocol: SPEC §1
    return found, missing


def _h36m_samples(data, proto: Protocol, target_frames: int) -> ProtocolSamples:
    if isinstance(data, MotionStore) and (data.dataset != "h36m" or data.fps != 25):
        raise InputError(f"{data.path}: the {proto.name} protocol needs an H3.6M store at 25 fps, got {data.dataset} at {data.fps:g} fps")
    seeds, targets, actions, skipped = [], [], [], []
    for action in H36M_ACTIONS:
        sequences, missing = _h36m_sequences(data, action)
        if missing:
            # Never report an action from a partial set of windows.
            warnings.warn(f"skipping {action}: missing {', '.join(missing)}", stacklevel=2)
            skipped.append(action)
            continue
        for sub, frames_of_sub in sequences.items():
            if len(frames_of_sub) - _SRNN_MARGIN <= _SRNN_FIRST:  # randint(16, T − 150) needs T − 150 > 16
                raise InputError(f"{getattr(data, 'path', data)}: S5/{action}_{sub} has {len(frames_of_sub)} frames at 25 fps; "
                                 f"the {proto.name} windows need more than {_SRNN_FIRST + _SRNN_MARGIN}")
        subs, starts = srnn_windows(len(sequences[1]), len(sequences[2]), rounds=proto.srnn_rounds)
        frames = np.arange(proto.seed_frames + target_frames)
        windows = np.empty((len(starts), len(frames), *sequences[1].shape[1:]), dtype=np.float32)
        for sub in (1, 2):
            pick = subs == sub
            windows[pick] = sequences[sub][starts[pick][:, None] + frames]  # (n, W, 32, 3)
        seeds.append(windows[:, : proto.seed_frames])
        targets.append(windows[:, proto.seed_frames :])
        actions += [action] * len(starts)
    if not seeds:
        raise InputError(f"{getattr(data, 'path', data)}: no H3.6M action of subject 5 is complete")
    return ProtocolSamples(proto, np.concatenate(seeds), np.concatenate(targets), np.array(actions), tuple(skipped))
