"""siMLPe's own H3.6M test, rewritten from its equations: the reference `posecast evaluate` must match.

An independent path from raw files to MPJPE, sharing no code with posecast's data, skeleton, model or
evaluation modules: it reads the exp-map files, runs siMLPe's forward kinematics (root position and
rotation zeroed, 32 joints, offsets in mm, left multiplication with row vectors, float32 as their
``expmap2rotmat_torch`` / ``fkl_torch``), draws the windows of ``find_indices_256`` (a fresh
``RandomState(1234567890)`` per action, 128 rounds of ``randint(16, T1 − 150)``, ``randint(16, T2 − 150)``),
runs the released network with its own tensor names (``reference_rollouts``: DCT → fc_in → 48 ×
[x + LN(FC_t(x))] → + input → fc_out → IDCT, first 10, + last frame; 3 roll-outs), writes the 22 joints
into the true 32, copies the six coinciding joints and averages the distance over all 32 joints
(siMLPe's ``test.py``), per action.

    python benchmarks/simlpe_reference_eval.py --raw ../shared/datasets/h36m_expmap \
        --weights ../shared/checkpoints/simlpe/h36m_model_40000.pth [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import torch

ACTIONS = [
    "walking",
    "eating",
    "smoking",
    "discussion",
    "directions",
    "greeting",
    "phoning",
    "posing",
    "purchases",
    "sitting",
    "sittingdown",
    "takingphoto",
    "waiting",
    "walkingdog",
    "walkingtogether",
]
# the 22 predicted joints and the twins of the end sites: docs/protocols/mpjpe.md#predicted-joints
USED = [2, 3, 4, 5, 7, 8, 9, 10, 12, 13, 14, 15, 17, 18, 19, 21, 22, 25, 26, 27, 29, 30]
TWINS = ([16, 20, 23, 24, 28, 31], [13, 19, 22, 13, 27, 30])
HORIZONS = {80: 1, 160: 3, 320: 7, 400: 9, 560: 13, 720: 17, 880: 21, 1000: 24}  # ms → 0-based target frame


def skeleton_mm():
    spec = json.loads((Path(__file__).resolve().parents[1] / "src/posecast/skeleton/skeletons.json").read_text())[
        "h36m"
    ]
    return spec["parents"], np.asarray(spec["bone_offsets_mm"], dtype=np.float32)


def read_rows(path: Path) -> np.ndarray:
    if path.with_suffix(".npz").is_file():
        return np.load(path.with_suffix(".npz"))["expmap"].astype(np.float32)
    return np.loadtxt(path, delimiter=",", dtype=np.float32)


def expmap_to_rotmat(r: torch.Tensor) -> torch.Tensor:
    """(N, 3) → (N, 3, 3): Rodrigues with siMLPe's +1e-7 in the axis normalisation, float32."""
    theta = torch.linalg.vector_norm(r, dim=1)
    axis = r / (theta[:, None] + 1e-7)
    k = torch.zeros(r.shape[0], 3, 3)
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axis[:, 2], axis[:, 1], -axis[:, 0]
    k = k - k.transpose(1, 2)
    s, c = torch.sin(theta)[:, None, None], torch.cos(theta)[:, None, None]
    return torch.eye(3).expand_as(k) + s * k + (1 - c) * (k @ k)


def positions(rows: np.ndarray, parents, offsets) -> np.ndarray:
    """(T, 99) exp-map rows at 50 fps → (T/2, 32, 3) mm at 25 fps, root zeroed (siMLPe's H36MEval)."""
    x = rows.reshape(-1, 33, 3).copy()
    x[:, :2] = 0  # root position and root rotation
    frames = x.shape[0]
    rot = expmap_to_rotmat(torch.from_numpy(x.reshape(-1, 3))).reshape(frames, 33, 3, 3)[:, 1:]
    pos = torch.from_numpy(offsets).expand(frames, -1, -1).clone()
    for i in range(1, 32):
        p = parents[i]
        if p > 0:  # siMLPe's fkl_torch never applies the root (its rotation is zero anyway)
            rot[:, i] = rot[:, i] @ rot[:, p]
            pos[:, i] = torch.from_numpy(offsets[i]) @ rot[:, p] + pos[:, p]
    return pos.numpy()[::2]


def windows_256(t1: int, t2: int) -> list[tuple[int, int]]:
    rng = np.random.RandomState(1234567890)
    out = []
    for _ in range(128):
        out.append((0, rng.randint(16, t1 - 150)))
        out.append((1, rng.randint(16, t2 - 150)))
    return out


def reference_rollouts(state: dict, seed: torch.Tensor, num_frames: int, *, out: int = 10) -> torch.Tensor:
    """The released network on its own tensor names, float32, (B, 50, 66) metres → (B, num_frames, 66)."""
    prefix = (
        "motion_transformer.transformer"
        if any(k.startswith("motion_transformer") for k in state)
        else "motion_mlp.mlps"
    )
    blocks = len({k.split(".")[2] for k in state if k.startswith(prefix)})
    n = state[f"{prefix}.0.fc0.fc.weight"].shape[0]
    dct = np.array(
        [
            [
                (math.sqrt(1 / n) if k == 0 else math.sqrt(2 / n)) * math.cos(math.pi * (i + 0.5) * k / n)
                for i in range(n)
            ]
            for k in range(n)
        ]
    )
    dct_t, idct_t = torch.tensor(dct).float(), torch.tensor(np.linalg.inv(dct)).float()
    window, outs = seed, []
    while sum(o.shape[1] for o in outs) < num_frames:
        x = torch.nn.functional.linear(dct_t @ window, state["motion_fc_in.weight"], state["motion_fc_in.bias"])
        x = x.transpose(1, 2)  # (B, C, S)
        h = x
        for i in range(blocks):
            y = torch.nn.functional.linear(h, state[f"{prefix}.{i}.fc0.fc.weight"], state[f"{prefix}.{i}.fc0.fc.bias"])
            mean = y.mean(1, keepdim=True)
            y = (y - mean) / (((y - mean) ** 2).mean(1, keepdim=True) + 1e-5).sqrt()
            h = h + y * state[f"{prefix}.{i}.norm0.alpha"] + state[f"{prefix}.{i}.norm0.beta"]
        h = h.transpose(1, 2)  # no residual around the stack (siMLPe's released code)
        h = torch.nn.functional.linear(h, state["motion_fc_out.weight"], state["motion_fc_out.bias"])
        pred = (idct_t @ h)[:, :out] + window[:, -1:]
        outs.append(pred)
        window = torch.cat([window[:, out:], pred], dim=1)
    return torch.cat(outs, dim=1)[:, :num_frames]


def evaluate(raw: Path, weights: Path) -> dict:
    parents, offsets = skeleton_mm()
    state = torch.load(weights, map_location="cpu", weights_only=True)
    result = {}
    for action in ACTIONS:
        files = [raw / "S5" / f"{action}_{sub}.txt" for sub in (1, 2)]
        if not all(f.is_file() or f.with_suffix(".npz").is_file() for f in files):
            continue  # protocol: docs/protocols/mpjpe.md#h36m-3d-256-and-h36m-3d-8 — a copy may lack S5 files
        seqs = [positions(read_rows(f), parents, offsets) for f in files]
        picks = windows_256(len(seqs[0]), len(seqs[1]))
        clips = np.stack([seqs[s][i : i + 75] for s, i in picks]) / 1000.0  # (256, 75, 32, 3) metres
        clips = torch.from_numpy(clips).float()
        seed = clips[:, :50, USED].reshape(len(picks), 50, 66)
        with torch.no_grad():
            pred = reference_rollouts(state, seed, 25).reshape(len(picks), 25, 22, 3)
        full = clips[:, 50:].clone()
        full[:, :, USED] = pred
        full[:, :, TWINS[0]] = full[:, :, TWINS[1]]
        mpjpe = torch.linalg.vector_norm(full * 1000 - clips[:, 50:] * 1000, dim=3).mean(2).mean(0)  # (25,)
        result[action] = {ms: float(mpjpe[k]) for ms, k in HORIZONS.items()}
    result["average"] = {ms: float(np.mean([result[a][ms] for a in result])) for ms in HORIZONS}
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--raw", type=Path, required=True)
    parser.add_argument("--weights", type=Path, required=True)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    if not (args.raw / "S5").is_dir():
        parser.error(
            f"--raw {args.raw}: no S5 folder (give the h36m_expmap folder, e.g. ../shared/datasets/h36m_expmap)"
        )
    if not args.weights.is_file():
        parser.error(f"--weights {args.weights}: no such file (siMLPe's h36m_model_40000.pth)")
    result = evaluate(args.raw, args.weights)
    print(f"{'ms':<16}" + "".join(f"{ms:>7}" for ms in HORIZONS))
    for action, row in result.items():
        print(f"{action:<16}" + "".join(f"{row[ms]:>7.2f}" for ms in HORIZONS))
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
