"""The windows a protocol scores, for models outside posecast: ``posecast windows`` writes them, ``score`` checks them.

An exported file (:func:`write_windows`) holds each window's ``seed`` and ``target`` as ``score`` takes
them (the metric family's :attr:`~posecast.evaluation.families.MetricFamily.windows`: exp-map rows of the
major joints for the rotation protocols, positions in mm of every joint for the 3D ones), its ``actions``,
``sequences`` and ``starts``, and the ``fingerprint`` of the window set (:func:`window_fingerprint`).
A predictions file that carries the fingerprint on, or ``score(..., data=STORE)``, lets
:func:`check_windows` tell whether the submitted targets are the protocol's.
"""

from __future__ import annotations

import hashlib
import io
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from posecast.errors import InputError, warn
from posecast.evaluation.protocols import Protocol, get_protocol
from posecast.evaluation.resolve import family_of, sampler_of
from posecast.evaluation.samples import ProtocolSamples, protocol_samples
from posecast.fileio import atomic_write_bytes
from posecast.skeleton import resolve_skeleton

__all__ = [
    "ProtocolWindows",
    "protocol_windows",
    "write_windows",
    "window_fingerprint",
    "expected_windows",
    "check_windows",
    "warn_window_count",
]

_CHUNK = 256  # windows converted at a time (FK of a few thousand 75-frame windows in float64 takes GBs at once)
#: largest |submitted − exported| target value still the same window (float32 rounding of mm or radians)
_TARGET_TOLERANCE = 1e-5  # relative to the largest value


@dataclass(frozen=True)
class ProtocolWindows:
    """The windows of one protocol and split, as ``score`` takes them.

    seed (N, Ts, F) / target (N, Tt, F) exp-map rows of the major joints (rotation protocols), or
    (N, Ts, J, 3) / (N, Tt, J, 3) positions in mm of every joint (3D protocols); actions, sequences (N,)
    names; starts (N,) the first seed frame in its sequence at the protocol's rate; unit: ``"rad"``, ``"mm"`` or
    ``"m"`` (the stochastic protocols: (N, T, P, 3) root-relative positions of the scored joints); extra: the
    family's other arrays (``MetricFamily.window_arrays``: the stochastic protocols' subjects and multimodal sets).
    """

    protocol: str
    seed: np.ndarray
    target: np.ndarray
    actions: np.ndarray
    sequences: np.ndarray
    starts: np.ndarray
    skeleton: str
    fps: float
    unit: str
    fingerprint: str
    extra: Mapping[str, np.ndarray] = field(default_factory=dict)

    def arrays(self) -> dict[str, np.ndarray]:
        """The ``.npz`` arrays of :func:`write_windows` (the names and numbers as 0-d arrays)."""
        arrays = {name: np.asarray(getattr(self, name)) for name in _FILE_FIELDS}
        return {**arrays, **{name: np.asarray(value) for name, value in self.extra.items()}}


_FILE_FIELDS = (
    "seed",
    "target",
    "actions",
    "sequences",
    "starts",
    "protocol",
    "skeleton",
    "fps",
    "unit",
    "fingerprint",
)


def window_fingerprint(protocol: str, target, actions=None) -> str:
    """``PROTOCOL:N:sha256`` of the window set: the protocol name, the targets as float32 and the actions.

    float32 because that is how the windows are written: a copy kept in float64 has the same print.
    No actions (AMASS) and empty names are the same.
    """
    target = np.ascontiguousarray(np.asarray(target), dtype=np.float32)
    names = np.full(len(target), "") if actions is None else np.asarray(actions).astype(str)
    digest = hashlib.sha256(f"{protocol}\0{target.shape}\0".encode())
    digest.update(target.tobytes())
    digest.update("\0".join(names.tolist()).encode())
    return f"{protocol}:{len(target)}:{digest.hexdigest()}"


def _as_windows(samples: ProtocolSamples) -> ProtocolWindows:
    proto = samples.protocol
    family, skeleton = family_of(proto), samples.scoring_skeleton()
    if family.windows is None:
        raise InputError(f"the windows of protocol {proto.name} (metric {family.name}) cannot be exported")

    def convert(expmap: np.ndarray) -> np.ndarray:
        parts = [family.windows(expmap[i : i + _CHUNK], skeleton) for i in range(0, len(expmap), _CHUNK)]
        return np.concatenate(parts) if parts else family.windows(expmap, skeleton)

    target = convert(samples.target)
    n = len(target)
    actions = samples.actions if samples.actions is not None else np.full(n, "", dtype=str)
    sequences = samples.sequences if samples.sequences is not None else np.full(n, "", dtype=str)
    starts = samples.starts if samples.starts is not None else np.full(n, -1, dtype=np.int64)
    return ProtocolWindows(
        protocol=proto.name,
        seed=convert(samples.seed),
        target=target,
        actions=np.asarray(actions, dtype=str),
        sequences=np.asarray(sequences, dtype=str),
        starts=np.asarray(starts, dtype=np.int64),
        skeleton=skeleton.name,
        fps=float(proto.fps),
        unit=family.unit,
        fingerprint=window_fingerprint(proto.name, target, samples.actions),
        extra=family.window_arrays(samples) if family.window_arrays is not None else {},
    )


def protocol_windows(
    data, protocol: str | Protocol, *, split: str = "test", target_frames: int | None = None
) -> ProtocolWindows:
    """The windows ``protocol`` scores on ``split`` of ``data`` (a store, its folder, a raw H3.6M or CMU
    folder, or ``"synthetic"``), as ``score`` takes them; ``posecast windows``."""
    return _as_windows(protocol_samples(data, protocol, split=split, target_frames=target_frames))


def write_windows(path: str | Path, windows: ProtocolWindows) -> Path:
    """Write ``windows`` as an ``.npz`` (atomically); ``numpy.load`` reads it without pickles."""
    buffer = io.BytesIO()
    np.savez(buffer, **windows.arrays())
    return atomic_write_bytes(path, buffer.getvalue())


def expected_windows(protocol: str | Protocol) -> int | None:
    """How many test windows the protocol scores on complete data (every action); None where the
    store decides (AMASS, BVH): its sampler's ``expected``."""
    proto = get_protocol(protocol)
    return sampler_of(proto).expected(proto)


def _fingerprint_parts(given: str) -> tuple[str, str]:
    """The protocol and window count of a :func:`window_fingerprint`; any other text is an :class:`InputError`."""
    parts = given.split(":")
    if len(parts) != 3 or not all(parts) or not parts[1].isascii() or not parts[1].isdigit():
        shown = given if len(given) <= 40 else given[:40] + "…"
        raise InputError(
            f"'fingerprint' {shown!r}: not a window fingerprint (PROTOCOL:N:SHA256, as `posecast windows` writes it)"
        )
    return parts[0], parts[1]


def check_windows(
    target,
    actions,
    *,
    protocol: str | Protocol,
    skeleton=None,
    rep: str | None = None,
    fingerprint=None,
    data=None,
    count_warning: bool = True,
) -> str | None:
    """Check submitted targets against the protocol's windows; returns how they were checked (None: not).

    ``fingerprint``: the one a predictions file carries on from ``posecast windows`` — it must be this
    protocol's and match the targets; ``data``: recompute the windows and compare the targets, as the
    family parses them (``skeleton``: a name or :class:`Skeleton`, default the protocol's; ``rep`` as
    ``score`` takes it), so rotation matrices match exported exp-maps. Without
    either, a number of windows other than the protocol's (:func:`expected_windows`) is a warning
    (``count_warning=False``: the caller warns, :func:`warn_window_count`, once the windows are scored).
    Mismatches are :class:`InputError`s: the numbers would not be the protocol's.
    """
    proto = get_protocol(protocol)
    target = np.asarray(target)
    n = len(target)
    how = None
    if fingerprint is not None:
        given = str(np.asarray(fingerprint))
        name, count = _fingerprint_parts(given)
        if name != proto.name:
            raise InputError(f"'fingerprint': the windows were exported for protocol {name}, not {proto.name}")
        if window_fingerprint(proto.name, target, actions) != given:
            raise InputError(
                f"'target' (and 'actions') are not the windows whose 'fingerprint' the file carries "
                f"({count} windows of {proto.name}): keep them as `posecast windows` wrote them"
            )
        how = "fingerprint"
    if data is not None:
        windows = protocol_windows(data, proto, target_frames=target.shape[1] if target.ndim > 1 else None)
        family, skeleton = family_of(proto), resolve_skeleton(skeleton or proto.skeleton)
        given = family.parse(target, skeleton=skeleton, rep=rep, name="target").to(torch.float64)
        exported = family.parse(windows.target, skeleton=skeleton, rep=None, name="windows").to(torch.float64)
        if given.shape != exported.shape:
            raise InputError(
                f"'target' {tuple(target.shape)} is not the {proto.name} windows of {data} "
                f"{tuple(windows.target.shape)}: export them with `posecast windows`"
            )
        gap = float((given - exported).abs().max()) if given.numel() else 0.0
        if not gap <= _TARGET_TOLERANCE * max(1.0, float(exported.abs().max())):
            raise InputError(
                f"'target' differs from the {proto.name} windows of {data} (by up to {gap:.3g}): "
                "other windows, or another order; export them with `posecast windows`"
            )
        if actions is not None and not np.array_equal(np.asarray(actions).astype(str), windows.actions):
            raise InputError(f"'actions' are not those of the {proto.name} windows of {data}")
        how = "data"
    if count_warning:
        warn_window_count(proto, n, how)
    return how


def warn_window_count(protocol: str | Protocol, n: int, how: str | None) -> None:
    """A warning where ``n`` scored windows are not the protocol's number (:func:`expected_windows`); ``how``: what
    :func:`check_windows` checked them against (None: nothing)."""
    proto = get_protocol(protocol)
    expected = expected_windows(proto)
    if expected is not None and n != expected:
        if how:
            warn(
                f"{n} windows scored (checked against the {how}), the {proto.name} protocol has {expected} on data "
                "with every action: not comparable with its published numbers"
            )
        else:
            warn(
                f"{n} windows scored, the {proto.name} protocol has {expected}: not the protocol's numbers "
                "(export its windows with `posecast windows`, or give --data to check them)"
            )
