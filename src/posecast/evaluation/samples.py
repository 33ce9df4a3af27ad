"""The windows of each protocol and split, from a prepared store or a raw H3.6M / CMU folder.

One function, :func:`protocol_samples`, serves test and validation alike: the protocol's sampler
(``Protocol.sampler``, an entry of :data:`posecast.evaluation.samplers.SAMPLERS`) cuts the windows of the
split it is asked for. The built-in samplers are registered at the end of this module, beside their window
functions; a raw folder's files are found through the dataset entry (``Dataset.raw_files``).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from posecast.data.datasets import Dataset, get_dataset
from posecast.data.store import MotionStore, SequenceRecord
from posecast.data.synthetic import write_synthetic_store
from posecast.data.windows import (
    _SRNN_FIRST,
    _SRNN_MARGIN,
    AMASS_WINDOW,
    amass_test_windows,
    amass_validation_windows,
    cmu_windows,
    dlow_windows,
    srnn_windows,
)
from posecast.errors import InputError, warn
from posecast.evaluation.protocols import Protocol, get_protocol
from posecast.evaluation.resolve import sampler_of
from posecast.evaluation.samplers import Sampler, register_sampler
from posecast.skeleton import Skeleton, get_skeleton

__all__ = ["ProtocolSamples", "protocol_samples", "protocol_records", "open_data", "synthetic_store", "SYNTHETIC"]

_SRNN_SEED = 50  # the SRNN and CMU draws place the seed/target boundary 50 frames after the draw


@dataclass(frozen=True)
class ProtocolSamples:
    """Seed and target windows of a protocol: local exp-maps of every skeleton joint, or — for a sampler of
    positions (``Sampler.values``, the stochastic protocols) — joint positions in metres of every joint, world
    frame, the root not subtracted (the protocol's family subtracts it: ``data.features.positions_to_features``).

    ``seed`` (N, Ts, J, 3), ``target`` (N, Tt, J, 3); ``actions`` (N,) names or None;
    ``skipped``: actions left out because files were missing (each named in a warning);
    ``skeleton``: the skeleton the windows are scored on (the protocol's preset, or the store's own);
    ``sequences`` (N,): the sequence each window is cut from; ``starts`` (N,): its first seed frame there
    (at the protocol's rate); ``subjects`` (N,): its subject, where the sampler says (the stochastic protocols:
    the sequence is then its name within the subject).
    """

    protocol: Protocol
    seed: np.ndarray
    target: np.ndarray
    actions: np.ndarray | None
    skipped: tuple[str, ...] = ()
    skeleton: Skeleton | None = None
    split: str = "test"
    sequences: np.ndarray | None = None
    starts: np.ndarray | None = None
    subjects: np.ndarray | None = None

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


def _subject_number(subject) -> int | None:
    text = str(subject).upper().removeprefix("S")
    return int(text) if text.isdigit() else None


def protocol_records(store: MotionStore, protocol: str | Protocol, split: str) -> list[SequenceRecord]:
    """The store's sequences of ``split`` as the protocol defines it: its subjects (H3.6M), else the store's split."""
    proto = get_protocol(protocol)
    subjects = proto.split_subjects(split)
    if subjects is None:
        return store.sequences(split)
    return [r for r in store.records if _subject_number(r.subject) in subjects]


def protocol_samples(
    data, protocol: str | Protocol, *, split: str = "test", target_frames: int | None = None
) -> ProtocolSamples:
    """All windows of ``protocol`` on ``split`` (``"test"`` or ``"validation"``) of ``data`` (a store,
    a store folder, a raw H3.6M or CMU folder, or ``"synthetic"``)."""
    proto = get_protocol(protocol)
    sampler = sampler_of(proto)
    data = open_data(data) if isinstance(data, (str, Path)) else data
    if target_frames is None:
        target_frames = (
            proto.validation_frames if split == "validation" and proto.validation_frames else proto.target_frames
        )
    target_frames = int(target_frames)
    most = sampler.longest_target(proto)
    if not 1 <= target_frames <= most:
        raise InputError(f"--target-frames must lie in 1..{most} for protocol {proto.name}, got {target_frames}")
    if isinstance(data, MotionStore):
        _check_store(data, proto, sampler)
    elif sampler.needs_store:
        raise InputError(
            f"{data}: the {proto.name} protocol needs a prepared store (run `posecast prepare {proto.dataset}` first)"
        )
    return sampler.windows(data, proto, split, target_frames)


def _check_store(store: MotionStore, proto: Protocol, sampler: Sampler) -> None:
    if sampler.values == "expmap":
        store.require_expmap(f"protocol {proto.name}")
    elif store.pose_values != sampler.values:
        made = "a generated store" if store.dataset == "synthetic" else f"a `posecast prepare {store.dataset}` store"
        raise InputError(
            f"{store.path}: holds {store.pose_values} values ({made}), not the joint positions in metres protocol "
            f"{proto.name} reads; `posecast prepare {proto.dataset}` prepares them"
        )
    if not proto.accepts_skeleton(store.skeleton):
        hint = "; score a store with its own skeleton with --protocol bvh-spl" if "skeleton_spec" in store.index else ""
        made = "a generated store" if store.dataset == "synthetic" else f"a store of `posecast prepare {store.dataset}`"
        raise InputError(
            f"{store.path}: {made} (skeleton {store.skeleton!r}) does not match protocol {proto.name} "
            f"({proto.skeleton}); `posecast prepare {proto.dataset}` prepares its data{hint}"
        )
    if abs(store.fps - proto.fps) > 1e-6:
        raise InputError(
            f"{store.path}: the {proto.name} windows are {proto.fps:g} fps frames, the store is at {store.fps:g} fps"
            + (f" (prepare it with --fps {proto.fps:g})" if proto.uses_data_skeleton else "")
        )


def _amass_samples(store: MotionStore, proto: Protocol, split: str, target_frames: int) -> ProtocolSamples:
    records = protocol_records(store, proto, split)
    if not records:
        raise InputError(f"{store.path}: the store has no {split} sequences")
    lengths = np.array([r.length for r in records])
    window = proto.seed_frames + target_frames
    if split == "test":
        # protocol: docs/protocols/rotation.md#amass-spl — windows of seed + 60 frames (180) with stride 120 over
        # every test sequence.
        local, starts = amass_test_windows(lengths)
    else:
        # protocol: docs/protocols/rotation.md#amass-spl — validation: one centred window per sequence.
        local, starts = amass_validation_windows(lengths, window=window)
        if len(local) == 0:
            raise InputError(f"{store.path}: no {split} sequence has the {window} frames a validation window needs")
    ids = np.array([r.id for r in records])[local]
    frames = store.gather(ids, starts, window)
    return ProtocolSamples(
        proto,
        frames[:, : proto.seed_frames],
        frames[:, proto.seed_frames :],
        None,
        skeleton=store.skeleton_object(),
        split=split,
        sequences=np.array([r.name for r in records], dtype=str)[local],
        starts=np.asarray(starts, dtype=np.int64),
    )


def _shift_samples(store: MotionStore, proto: Protocol, split: str, target_frames: int) -> ProtocolSamples:
    """Every window of seed + target frames starting each ``proto.shift`` frames of each sequence of ``split``."""
    records = protocol_records(store, proto, split)
    if not records:
        raise InputError(f"{store.path}: the store has no {split} sequences")
    full = proto.seed_frames + proto.target_frames
    # protocol: docs/protocols/mpjpe.md#amass-3d-and-3dpw-3d — valid_frames = arange(0, T − 75 + 1, 5) per
    # sequence (HisRepItself's shift_step)
    local, starts = amass_test_windows([r.length for r in records], window=full, stride=proto.shift)
    if len(local) == 0:
        raise InputError(f"{store.path}: no {split} sequence has the {full} frames of a {proto.name} window")
    ids = np.array([r.id for r in records])[local]
    frames = store.gather(ids, starts, proto.seed_frames + target_frames)
    seed, target = frames[:, : proto.seed_frames], frames[:, proto.seed_frames :]
    return ProtocolSamples(proto, seed, target, None, skeleton=store.skeleton_object(), split=split)


def _sequence_name(record: SequenceRecord) -> str:
    """A record's sequence within its subject (``"Validate/S1/Walking 1 chunk0"`` → ``"Walking 1 chunk0"``)."""
    prefix = f"{record.subject}/"
    return record.name[len(prefix) :] if record.subject and record.name.startswith(prefix) else record.name


def _dlow_samples(store: MotionStore, proto: Protocol, split: str, target_frames: int) -> ProtocolSamples:
    """DLow's windows of joint positions: starts 0, t_his, 2·t_his, … before L − (t_his + t_pred) in every sequence
    of the split, in the store's record order (the file's subjects, then its sequences), starts ascending."""
    settings = proto.stochastic
    # protocol: docs/protocols/stochastic.md#validation — the benchmark has no validation split: validation
    # reads DLow's windows of the training split (early stopping on the test windows would select on them).
    source = "train" if split == "validation" else split
    records = [r for r in store.records if r.split == source]
    if not records:
        raise InputError(f"{store.path}: the store has no {source} sequences (the {proto.name} {split} windows)")
    # protocol: docs/protocols/stochastic.md#windows — range(0, L − (t_his + t_pred), t_his): the bound excluded
    local, starts = dlow_windows([r.length for r in records], history=proto.seed_frames, future=proto.target_frames)
    if len(local) == 0:
        full = proto.seed_frames + proto.target_frames
        raise InputError(
            f"{store.path}: no {source} sequence is longer than the {full} frames of a {proto.name} window"
        )
    if split == "validation" and 0 < settings.validation_windows < len(local):
        keep = np.unique(np.linspace(0, len(local) - 1, settings.validation_windows).round().astype(np.int64))
        local, starts = local[keep], starts[keep]
    frames = store.gather(np.array([r.id for r in records])[local], starts, proto.seed_frames + target_frames)
    subjects = np.array([r.subject or "" for r in records], dtype=str)[local]
    sequences = np.array([_sequence_name(r) for r in records], dtype=str)[local]
    return ProtocolSamples(
        proto,
        frames[:, : proto.seed_frames],
        frames[:, proto.seed_frames :],
        np.array([r.action or "" for r in records], dtype=str)[local],
        skeleton=store.skeleton_object(),
        split=split,
        sequences=sequences,
        starts=np.asarray(starts, dtype=np.int64),
        subjects=subjects,
    )


def _raw_sequence(data: Path, entry: Dataset, **where) -> tuple[np.ndarray | None, str]:
    """One sequence of a raw folder, read at the protocol rate as its dataset entry says (``Dataset.raw_files``),
    or None; and where it would be (the first candidate file, and the others' types)."""
    files = entry.raw_files(data, **where)
    path = next((f for f in files if f.is_file()), None)
    others = f" (or {', '.join(f.suffix for f in files[1:])})" if len(files) > 1 else ""
    return (None if path is None else entry.reader(path).expmap), f"{files[0]}{others}"


def _h36m_pair(data, subject: int, action: str, entry: Dataset) -> tuple[dict[int, np.ndarray], list[str]]:
    """Subactions 1 and 2 of ``action`` of ``subject`` at 25 fps, (T, 32, 3) each, and what is missing."""
    found, missing = {}, []
    for sub in (1, 2):
        if isinstance(data, MotionStore):
            recs = [
                r
                for r in data.records
                if _subject_number(r.subject) == subject and r.action == action and r.subaction == sub
            ]
            if recs:
                found[sub] = np.asarray(data.poses(recs[0]))
            else:
                missing.append(f"{data.path}: S{subject}/{action}_{sub}")
        else:
            # protocol: docs/datasets.md#h36m — 25 fps
            frames, where = _raw_sequence(data, entry, split=None, subject=subject, action=action, subaction=sub)
            if frames is None:
                missing.append(where)
            else:
                found[sub] = frames
    return found, missing


def _window_frames(proto: Protocol, target_frames: int) -> np.ndarray:
    # protocol: docs/protocols/mpjpe.md#h36m-3d-256-and-h36m-3d-8 — frames [draw + 50 − I, draw + 50 + T): the target
    # always starts 50 frames after the draw; a protocol with fewer input frames I takes the last ones.
    return np.arange(_SRNN_SEED - proto.seed_frames, _SRNN_SEED + target_frames)


def _cut(pieces: list[tuple[list[np.ndarray], np.ndarray, np.ndarray]], frames: np.ndarray) -> np.ndarray:
    """Windows ``sequences[which[n]][starts[n] + frames]`` of every ``(sequences, which, starts)`` piece, in
    order → (N, W, J, 3), written straight into one array (no per-action copies to concatenate)."""
    total = sum(len(starts) for _, _, starts in pieces)
    out = np.empty((total, len(frames), *pieces[0][0][0].shape[1:]), dtype=np.float32)
    begin = 0
    for sequences, which, starts in pieces:
        block = out[begin : begin + len(starts)]
        for k, sequence in enumerate(sequences):  # one gather per source sequence (two or one), not per window
            pick = which == k
            block[pick] = sequence[starts[pick][:, None] + frames]
        begin += len(starts)
    return out


def _srnn_samples(data, proto: Protocol, split: str, target_frames: int) -> ProtocolSamples:
    if isinstance(data, MotionStore) and data.dataset != "h36m":
        raise InputError(f"{data.path}: the {proto.name} protocol needs an H3.6M store, got {data.dataset}")
    (subject,) = proto.split_subjects(split)
    rounds = proto.validation_rounds if split == "validation" and proto.validation_rounds else proto.rounds
    frames = _window_frames(proto, target_frames)
    entry = get_dataset(proto.dataset)
    windows, actions, skipped, names, firsts = [], [], [], [], []
    for action in entry.actions:
        sequences, missing = _h36m_pair(data, subject, action, entry)
        if missing:
            # Never report an action from a partial set of windows.
            warn(f"skipping {action}: missing {', '.join(missing)}")
            skipped.append(action)
            continue
        for sub, frames_of_sub in sequences.items():
            if len(frames_of_sub) - _SRNN_MARGIN <= _SRNN_FIRST:  # randint(16, T − 150) needs T − 150 > 16
                raise InputError(
                    f"{getattr(data, 'path', data)}: S{subject}/{action}_{sub} has {len(frames_of_sub)} frames at "
                    f"25 fps; the {proto.name} windows need more than {_SRNN_FIRST + _SRNN_MARGIN}"
                )
        subs, starts = srnn_windows(len(sequences[1]), len(sequences[2]), rounds=rounds)
        windows.append(([sequences[1], sequences[2]], subs - 1, starts))
        actions += [action] * len(starts)
        names += [f"S{subject}/{action}_{sub}" for sub in subs.tolist()]
        firsts.append(starts + frames[0])
    if not windows:
        raise InputError(f"{getattr(data, 'path', data)}: no H3.6M action of subject {subject} is complete")
    return _split_windows(proto, _cut(windows, frames), np.array(actions), tuple(skipped), split, names, firsts)


def _cmu_test_file(data, action: str, split: str, entry: Dataset) -> tuple[np.ndarray | None, str]:
    """The 60 Hz exp-maps (T, 38, 3) of ``{action}_1`` of the split (one test file per action:
    docs/protocols/rotation.md#cmu-euler-8)."""
    if isinstance(data, MotionStore):
        recs = [r for r in data.sequences(split) if r.action == action and r.name.split("/")[-1] == f"{action}_1"]
        return (np.asarray(data.poses(recs[0])) if recs else None), f"{data.path}: {split} {action}/{action}_1"
    folder = entry.split_aliases.get(split, split)  # protocol: docs/datasets.md#cmu — validation reads test files
    return _raw_sequence(data, entry, split=folder, subject=None, action=action, subaction=1)


def _cmu_samples(data, proto: Protocol, split: str, target_frames: int) -> ProtocolSamples:
    if isinstance(data, MotionStore) and data.dataset != "cmu":
        raise InputError(f"{data.path}: the {proto.name} protocol needs a CMU store, got {data.dataset}")
    frames = _window_frames(proto, target_frames)
    entry = get_dataset(proto.dataset)
    windows, actions, skipped, names, firsts = [], [], [], [], []
    for action in entry.actions:
        sequence, where = _cmu_test_file(data, action, split, entry)
        if sequence is None:
            warn(f"skipping {action}: missing {where}")
            skipped.append(action)
            continue
        starts = cmu_windows(len(sequence), draws=proto.rounds, name=where)
        windows.append(([sequence], np.zeros(len(starts), dtype=np.int64), starts))
        actions += [action] * len(starts)
        names += [f"{action}/{action}_1"] * len(starts)
        firsts.append(starts + frames[0])
    if not windows:
        raise InputError(
            f"{getattr(data, 'path', data)}: no CMU test file of the {len(entry.actions)} actions was found"
        )
    return _split_windows(proto, _cut(windows, frames), np.array(actions), tuple(skipped), split, names, firsts)


def _split_windows(proto, windows, actions, skipped, split, names, firsts) -> ProtocolSamples:
    seed, target = windows[:, : proto.seed_frames], windows[:, proto.seed_frames :]
    return ProtocolSamples(
        proto,
        seed,
        target,
        actions,
        skipped,
        skeleton=get_skeleton(proto.skeleton),
        split=split,
        sequences=np.array(names, dtype=str),
        starts=np.concatenate(firsts).astype(np.int64),
    )


def _srnn_expected(proto: Protocol) -> int:
    long_enough = 10_000  # any subaction long enough for every draw: the count does not depend on it
    return len(get_dataset(proto.dataset).actions) * len(srnn_windows(long_enough, long_enough, rounds=proto.rounds)[1])


# protocol: docs/protocols/rotation.md, docs/protocols/mpjpe.md, docs/protocols/stochastic.md#windows — the built-in
# samplers. AMASS windows are 180 frames (120 seed + at most 60 target); Martinez's SRNN draws keep 150 frames clear
# after the draw (50 seed + at most 100 target); a CMU draw leaves 75 frames (50 + 25); the shift and DLow windows
# are the protocol's seed + target frames.
for _sampler in (
    Sampler(
        "amass",
        "SPL's AMASS windows: seed + 60 frames every 120 frames of each test sequence, one centred in each "
        "validation sequence",
        windows=_amass_samples,
        longest_target=lambda proto: AMASS_WINDOW - proto.seed_frames,
    ),
    Sampler(
        "srnn",
        "Martinez's SRNN draws per H3.6M action (rounds of two, one per subaction)",
        windows=_srnn_samples,
        longest_target=lambda proto: _SRNN_MARGIN - _SRNN_SEED,
        needs_store=False,
        expected=_srnn_expected,
    ),
    Sampler(
        "cmu",
        "Li et al.'s / LTD's draws per CMU test file",
        windows=_cmu_samples,
        longest_target=lambda proto: proto.target_frames,
        needs_store=False,
        expected=lambda proto: len(get_dataset(proto.dataset).actions) * proto.rounds,
    ),
    Sampler(
        "shift",
        "every window starting each `shift` frames of every sequence (HisRepItself's, siMLPe's AMASS and 3DPW)",
        windows=_shift_samples,
        longest_target=lambda proto: proto.target_frames,
        takes_shift=True,
    ),
    Sampler(
        "dlow",
        "DLow's windows of joint positions: starts every t_his frames before each sequence's last window, the test "
        "split (validation: the training split's)",
        windows=_dlow_samples,
        longest_target=lambda proto: proto.target_frames,
        expected=lambda proto: proto.stochastic.windows if proto.stochastic else None,
        values="positions",
    ),
):
    register_sampler(_sampler)
