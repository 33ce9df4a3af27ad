"""Procedural motion on the SMPL skeleton: the built-in data for tests and the demo.

Four kinds of periodic motion — ``walk``, ``run``, ``arm_swing`` and ``turn`` (torso and hip yaw
while stepping in place; the protocol does not model the root, so turning lives in the spine) —
with per-sequence stride frequency (speed), amplitude and phase, a slow drift of the frequency
and a small smooth noise. The structure is learnable: every joint follows one gait phase, and
joints along a chain are coupled with fixed phase lags (knee after hip, ankle after knee, elbow
after shoulder, head after spine), so a small RNN can beat zero-velocity on it.

Conventions (SMPL rest pose: y up, x to the body's left, z forward; right multiplication): each
joint's local rotation is ``R_x(a) · R_y(b) · R_z(c)`` of three angles; hip/shoulder flexion is a
negative x angle, knee flexion a positive one; the shoulders' z angle lowers the T-pose arms.
Everything is vectorized over frames; sequence ``i`` of seed ``s`` is the same whatever the
number of sequences asked for.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from posecast.data.datasets import Dataset, register_dataset
from posecast.data.motion import Motion
from posecast.data.store import MotionStore, StoreWriter

__all__ = ["SYNTHETIC", "SYNTHETIC_KINDS", "generate", "generate_one", "write_synthetic_store"]

SYNTHETIC_KINDS = ("walk", "run", "arm_swing", "turn")

# SMPL joint indices
_L_HIP, _R_HIP, _SPINE1, _L_KNEE, _R_KNEE, _SPINE2, _L_ANKLE, _R_ANKLE, _SPINE3 = 1, 2, 3, 4, 5, 6, 7, 8, 9
_NECK, _L_COLLAR, _R_COLLAR, _HEAD, _L_SHOULDER, _R_SHOULDER, _L_ELBOW, _R_ELBOW = 12, 13, 14, 15, 16, 17, 18, 19
_BODY = 22  # joints 0–21 move; the hands 22, 23 stay identity as in AMASS

# Per kind: stride frequency range (Hz) and the gait amplitudes (rad).
_STYLES = {
    "walk": dict(
        freq=(0.8, 1.1),
        hip=0.45,
        knee=0.9,
        ankle=0.25,
        arm=0.35,
        elbow0=0.25,
        elbow=0.2,
        twist=0.12,
        lean=0.05,
        yaw=0.0,
    ),
    "run": dict(
        freq=(1.2, 1.6), hip=0.7, knee=1.5, ankle=0.35, arm=0.6, elbow0=0.7, elbow=0.35, twist=0.18, lean=0.2, yaw=0.0
    ),
    "arm_swing": dict(
        freq=(0.5, 0.9), hip=0.05, knee=0.1, ankle=0.03, arm=0.9, elbow0=0.3, elbow=0.5, twist=0.1, lean=0.02, yaw=0.0
    ),
    "turn": dict(
        freq=(0.6, 0.9), hip=0.25, knee=0.5, ankle=0.1, arm=0.15, elbow0=0.2, elbow=0.1, twist=0.05, lean=0.0, yaw=0.5
    ),
}
_ARM_DOWN = 1.25  # rad: lowers the T-pose arms to the sides
# The elbow bends about its y axis, the middle angle of Martinez's Euler decomposition, which is
# singular at ±π/2: there Euler errors wrap and stop agreeing with joint angles. Elbows stay below
# this (peak flexion 0.7 + 1.2 · 0.35 ≈ 1.1 rad when running), so, as in real AMASS motion, almost
# no frame lies near the singularity (tests/data/test_synthetic.py compares with ACCAD).
_ELBOW_MAX = 1.15
_NOISE = 0.02  # rad: amplitude of the smooth per-channel noise


def _smooth_noise(rng: np.random.Generator, t: np.ndarray, shape: tuple[int, ...], *, amplitude: float) -> np.ndarray:
    """(T, *shape) sum of three slow sinusoids (0.2–1 Hz) per channel: smooth, zero-mean."""
    freq = rng.uniform(0.2, 1.0, size=(3, *shape))
    phase = rng.uniform(0, 2 * np.pi, size=(3, *shape))
    waves = np.sin(2 * np.pi * freq[None] * t.reshape(-1, *([1] * (len(shape) + 1))) + phase[None])  # (T, 3, *shape)
    return waves.sum(axis=1) * (amplitude / 3)


def _angles(kind: str, t: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, dict]:
    """(T, 24, 3) per-joint (x, y, z) angles of one sequence, and its parameters."""
    style = _STYLES[kind]
    freq = rng.uniform(*style["freq"])
    amp = rng.uniform(0.7, 1.2)
    phase0 = rng.uniform(0, 2 * np.pi)
    drift_period, drift_phase = rng.uniform(4.0, 10.0), rng.uniform(0, 2 * np.pi)
    lag = rng.uniform(0.6, 0.9)  # chain coupling: child joint lags its parent by this phase
    anti = 1.0 if kind != "arm_swing" else float(rng.integers(0, 2))  # arms in or out of phase
    # Speed drifts slowly (±8 %); the phase integrates the instantaneous frequency.
    inst = freq * (1 + 0.08 * np.sin(2 * np.pi * t / drift_period + drift_phase))
    dt = np.diff(t, prepend=t[0])
    phi = phase0 + 2 * np.pi * np.cumsum(inst * dt)  # (T,)

    a = np.zeros((len(t), 24, 3))
    for side, (hip, knee, ankle, shoulder, elbow, sign) in enumerate(
        [
            (_L_HIP, _L_KNEE, _L_ANKLE, _L_SHOULDER, _L_ELBOW, -1.0),
            (_R_HIP, _R_KNEE, _R_ANKLE, _R_SHOULDER, _R_ELBOW, 1.0),
        ]
    ):
        p = phi + np.pi * side  # the right leg half a cycle after the left
        a[:, hip, 0] = -0.1 - amp * style["hip"] * np.sin(p)
        a[:, knee, 0] = 0.05 + amp * style["knee"] * ((1 + np.sin(p - lag)) / 2) ** 2
        a[:, ankle, 0] = amp * style["ankle"] * np.sin(p - 2 * lag)
        # Arms swing against the leg of the same side (anti = 1) or together (arm_swing, anti = 0).
        q = phi + np.pi * side * anti
        a[:, shoulder, 0] = amp * style["arm"] * np.sin(q + np.pi * anti)
        a[:, shoulder, 2] = sign * _ARM_DOWN
        flexion = style["elbow0"] + amp * style["elbow"] * (1 + np.sin(q + np.pi * anti - lag)) / 2
        a[:, elbow, 1] = sign * np.minimum(flexion, _ELBOW_MAX)
        a[:, _L_COLLAR + side, 2] = sign * 0.05 * amp * np.sin(2 * q)
    twist = amp * style["twist"] * np.sin(phi)
    for joint, share in ((_SPINE1, 0.4), (_SPINE2, 0.3), (_SPINE3, 0.3)):
        a[:, joint, 0] = style["lean"] * share
        a[:, joint, 1] = share * twist
    a[:, _NECK, 0] = 0.04 * amp * np.sin(2 * phi - lag)  # head bob at twice the stride rate
    a[:, _NECK, 1] = -0.5 * twist  # the head counters the torso twist
    params = {"kind": kind, "freq": freq, "amplitude": amp, "phase": phase0, "lag": lag}
    if style["yaw"]:
        turn_freq, turn_phase = rng.uniform(0.15, 0.35), rng.uniform(0, 2 * np.pi)
        yaw = amp * style["yaw"] * np.sin(2 * np.pi * turn_freq * t + turn_phase)
        yaw_late = amp * style["yaw"] * np.sin(2 * np.pi * turn_freq * t + turn_phase - lag)
        for joint, share in ((_SPINE1, 0.35), (_SPINE2, 0.35), (_SPINE3, 0.3)):
            a[:, joint, 1] += share * yaw
        a[:, (_L_HIP, _R_HIP), 1] += 0.3 * yaw[:, None]
        a[:, _NECK, 1] += 0.3 * yaw_late
        a[:, _HEAD, 1] += 0.2 * yaw_late
        params["turn_freq"] = turn_freq
    a[:, 1:_BODY] += _smooth_noise(rng, t, (_BODY - 1, 3), amplitude=_NOISE)  # the root stays identity
    return a, params


def _angles_to_expmap(angles: np.ndarray) -> np.ndarray:
    """(T, J, 3) angles → (T, J, 3) axis-angle of ``R_x(a) R_y(b) R_z(c)``."""
    import roma  # here: its import costs about a second (torch._dynamo)
    import torch

    x = torch.from_numpy(angles)
    eye = torch.eye(3, dtype=x.dtype)
    rx, ry, rz = (roma.rotvec_to_rotmat(x[..., i : i + 1] * eye[i]) for i in range(3))
    return roma.rotmat_to_rotvec(rx @ ry @ rz).to(torch.float32).numpy()


def generate_one(index: int, *, seed: int, length: int = 600, fps: float = 60.0, kind: str | None = None) -> Motion:
    """Sequence ``index`` of the synthetic set ``seed``: (length, 24, 3) on ``smpl`` at ``fps``."""
    rng = np.random.default_rng([seed, index])  # one stream per sequence: independent of the set size
    kind = kind if kind is not None else SYNTHETIC_KINDS[int(rng.integers(len(SYNTHETIC_KINDS)))]
    if kind not in _STYLES:
        raise ValueError(f"unknown synthetic motion kind {kind!r}; expected one of {SYNTHETIC_KINDS}")
    t = np.arange(length, dtype=np.float64) / fps
    angles, params = _angles(kind, t, rng)
    expmap = _angles_to_expmap(angles)
    meta = {**params, "name": f"synthetic/{index:05d}_{kind}", "seed": seed, "index": index, "source": "synthetic"}
    return Motion(expmap=expmap, trans=None, fps=fps, skeleton="smpl", meta=meta)


def generate(
    num_sequences: int, *, seed: int = 0, length: int = 600, fps: float = 60.0, kinds: tuple[str, ...] | None = None
) -> list[Motion]:
    """``num_sequences`` synthetic motions; deterministic for ``seed``.

    ``kinds`` cycles a fixed list instead of random kinds.
    """
    return [
        generate_one(i, seed=seed, length=length, fps=fps, kind=None if kinds is None else kinds[i % len(kinds)])
        for i in range(num_sequences)
    ]


#: generated, not read: no reader, no raw files (``--data synthetic`` or :func:`write_synthetic_store`).
SYNTHETIC = register_dataset(
    Dataset(
        name="synthetic",
        reader=None,
        skeleton="smpl",
        fps=60.0,
        source_fps=60.0,
        description="procedural SMPL motion (walk, run, arm swing, turn): posecast demo, --data synthetic",
    )
)


def write_synthetic_store(
    out_dir: str | Path, num_sequences: int = 40, seed: int = 0, length: int = 600, *, fps: float = 60.0
) -> MotionStore:
    """Write a prepared store of synthetic motions and open it.

    The last 10 % (at least one) of the sequences are ``test``, the 10 % before them ``validation``,
    the rest ``train``; kinds are random per sequence, so every split mixes them.
    """
    if num_sequences < 3:
        raise ValueError(f"a synthetic store needs at least 3 sequences (train, validation, test), got {num_sequences}")
    n_hold = max(1, round(0.1 * num_sequences))
    with StoreWriter(out_dir, dataset=SYNTHETIC.name, skeleton=SYNTHETIC.skeleton, fps=fps) as writer:
        for i in range(num_sequences):
            split = (
                "test" if i >= num_sequences - n_hold else "validation" if i >= num_sequences - 2 * n_hold else "train"
            )
            motion = generate_one(i, seed=seed, length=length, fps=fps)
            writer.add(motion, name=motion.meta["name"], split=split, action=motion.meta["kind"], source="synthetic")
    return MotionStore.open(out_dir)
