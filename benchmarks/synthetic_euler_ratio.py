"""Issue #9 C1: does the synthetic generator look like real motion to the Euler metric?

    python benchmarks/synthetic_euler_ratio.py [--accad ../shared/datasets/amass_accad_body66]

Prints, for the demo's synthetic motion and for real ACCAD motion: the largest share (over the
major joints) of frames whose Martinez middle Euler angle lies within ~18° of ±π/2 (where the Euler
error wraps), and the Euler / joint-angle ratio (sums until 1000 ms, amass-spl metrics) of the poses
perturbed by 0.05 rad on every joint, as a good model's errors would be.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from posecast.data.formats.amass import read_amass
from posecast.data.synthetic import SYNTHETIC_KINDS, generate
from posecast.evaluation import score
from posecast.rotations import expmap_to_rotmat
from posecast.skeleton import get_skeleton


def stats(expmap: np.ndarray) -> tuple[float, float]:
    major = list(get_skeleton("smpl").major_joints)
    rot = expmap_to_rotmat(torch.from_numpy(expmap[:, major]).double())  # (F, K, 3, 3)
    near = float((rot[..., 0, 2].abs() > 0.95).double().mean(0).max())
    frames = len(rot) // 60 * 60
    target = rot[:frames].reshape(-1, 60, len(major), 3, 3)
    gen = torch.Generator().manual_seed(0)
    pred = target @ expmap_to_rotmat(0.05 * torch.randn(*target.shape[:-2], 3, generator=gen, dtype=torch.float64))
    until = score(pred.flatten(-3).numpy(), target.flatten(-3).numpy(), protocol="amass-spl", skeleton="smpl")["until"][
        "60"
    ]
    return near, until["euler"] / until["joint_angle"]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--accad", default="../shared/datasets/amass_accad_body66")
    args = parser.parse_args()
    synthetic = np.concatenate([m.expmap for m in generate(24, seed=0, length=600, kinds=SYNTHETIC_KINDS)])
    rows = [("synthetic (24 sequences, 4 kinds)", synthetic)]
    files = sorted(Path(args.accad).rglob("*.npz"))[::4]
    if files:
        rows.append((f"ACCAD ({len(files)} files)", np.concatenate([read_amass(f).expmap for f in files])))
    for name, expmap in rows:
        near, ratio = stats(expmap)
        print(
            f"{name}: frames near the Euler singularity (worst joint) {100 * near:.1f}%, "
            f"Euler / joint angle {ratio:.2f}"
        )


if __name__ == "__main__":
    main()
