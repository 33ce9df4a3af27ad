"""The tables of benchmarks/train_generative.sh: every scored stage of every run on humaneva-dlow (K = 50, both
averaging rules), the seeds side by side and their mean, the learning curves, and the spread of bone lengths.

    python benchmarks/generative_table.py [OUT] [--realism-windows 16] [--data STORE] [--extra LABEL=CHECKPOINT ...]

OUT (default benchmarks/out/generative) holds the runs ``PRESET-seedS`` with ``stages/step-K.pt`` and, after
``train_generative.sh score``, ``eval/curve-K.json``. The bone-length spread (``posecast.metrics.realism``: each
bone's standard deviation over the K futures and the frames of a window, mean over bones and windows, mm) is
computed here on ``--realism-windows`` test windows spread over the set, from the last stage all seeds of a preset
reached, beside the
same spread of the true futures (over their frames: HumanEva-I's bones are not rigid), and of any ``--extra``
checkpoint (e.g. the imported STARS).
"""

from __future__ import annotations

import argparse
import json
import re
import warnings
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch

METRICS = ("apd", "ade", "fde", "mmade", "mmfde")


def runs(out: Path) -> dict[tuple[str, int], dict[int, dict]]:
    """``{(preset, seed): {steps: result}}`` of every scored stage."""
    found: dict[tuple[str, int], dict[int, dict]] = defaultdict(dict)
    for path in sorted(out.glob("*-seed*/eval/curve-*.json")):
        match = re.fullmatch(r"(.+)-seed(\d+)", path.parent.parent.name)
        preset = match.group(1).replace("humaneva-", "humaneva/", 1)
        steps = int(path.stem.removeprefix("curve-"))
        found[(preset, int(match.group(2)))][steps] = json.loads(path.read_text())
    return dict(found)


def _row(values) -> str:
    return " | ".join(f"{v:.4f}" for v in values)


def stage_table(found) -> None:
    """Every (preset, steps) under both rules: the mean over its seeds ± half their range (one seed: its values);
    each seed's own values are in :func:`curves`."""
    by_stage: dict[tuple[str, int], dict[int, dict]] = defaultdict(dict)
    for (preset, seed), stages in found.items():
        for steps, result in stages.items():
            by_stage[(preset, steps)][seed] = result
    print("| preset | steps | seeds | rule | APD | ADE | FDE | MMADE | MMFDE |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (preset, steps), seeds in sorted(by_stage.items()):
        for rule in ("all", "skip-singletons"):
            stack = np.array([[r["rules"][rule][m] for m in METRICS] for _, r in sorted(seeds.items())])
            half = (stack.max(0) - stack.min(0)) / 2
            cells = " | ".join(
                f"{m:.4f} ± {h:.4f}" if len(stack) > 1 else f"{m:.4f}" for m, h in zip(stack.mean(0), half)
            )
            print(f"| {preset} | {steps} | {', '.join(map(str, sorted(seeds)))} | {rule} | {cells} |")


def curves(found) -> None:
    print("\n| run | " + " | ".join(["steps", "APD", "ADE", "FDE", "MMADE", "MMFDE"]) + " |")
    print("|---|---|---|---|---|---|---|")
    for (preset, seed), stages in sorted(found.items()):
        for steps, result in sorted(stages.items()):
            row = [result["rules"]["all"][m] for m in METRICS]
            print(f"| {preset} seed {seed} | {steps} | {_row(row)} |")


def realism(found, out: Path, store: Path, count: int, extra: dict[str, Path]) -> None:
    from posecast.evaluation import window_futures
    from posecast.evaluation.samples import protocol_samples
    from posecast.evaluation.viewer import pick_windows
    from posecast.forecaster import Forecaster
    from posecast.metrics.realism import bone_length_spread

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        samples = protocol_samples(store, "humaneva-dlow")
    pick = pick_windows(len(samples.seed), count)
    print(
        f"\nBone-length spread (mm) over K = 50 futures × 60 frames of {len(pick)} test windows, at the last stage "
        "all seeds of a preset reached"
    )
    print("\n| run | steps | bone-length spread (mm) |\n|---|---|---|")
    truth = None
    shared: dict[str, set[int]] = {}  # a preset's stages that all its seeds reached: compared at the same budget
    for (preset, _), stages in found.items():
        shared[preset] = shared.get(preset, set(stages)) & set(stages)
    checkpoints = {
        (f"{preset} seed {seed}", max(shared[preset])): out / f"{preset.replace('/', '-')}-seed{seed}" / "stages"
        for (preset, seed), stages in sorted(found.items())
    }
    checkpoints = {key: folder / f"step-{key[1]}.pt" for key, folder in checkpoints.items()}
    checkpoints.update({(label, ""): path for label, path in extra.items()})
    for (label, steps), path in checkpoints.items():
        drawn = window_futures({label: Forecaster.load(path)}, samples, windows=pick)
        parents = drawn.skeleton.parents
        futures = torch.from_numpy(drawn.futures[label])  # (n, K, T, J, 3) m
        spread = bone_length_spread(futures, parents, dims=(1, 2)).mean().item() * 1000
        truth = bone_length_spread(torch.from_numpy(drawn.truth), parents, dims=(1,)).mean().item() * 1000
        print(f"| {label} | {steps} | {spread:.1f} |")
    if truth is not None:
        print(f"| the true futures (over frames) | | {truth:.1f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", type=Path, default=Path("benchmarks/out/generative"))
    parser.add_argument("--data", type=Path, default=None, help="the HumanEva-I store (default OUT/store)")
    parser.add_argument("--realism-windows", type=int, default=16, help="test windows of the bone-length spread")
    parser.add_argument("--extra", action="append", default=[], metavar="LABEL=CHECKPOINT", help="also this model")
    args = parser.parse_args()
    found = runs(args.out)
    if not found:
        raise SystemExit(f"{args.out}: no scored stages (run benchmarks/train_generative.sh score first)")
    torch.set_num_threads(1)
    stage_table(found)
    curves(found)
    if args.realism_windows > 0:
        extra = dict(item.split("=", 1) for item in args.extra)
        realism(
            found,
            args.out,
            args.data or args.out / "store",
            args.realism_windows,
            {k: Path(v) for k, v in extra.items()},
        )


if __name__ == "__main__":
    main()
