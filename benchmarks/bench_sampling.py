"""Sampling time of the generative presets: K futures (default 50) of one window, and of every test window.

For each preset the model of its config (untrained: sampling costs the same whatever the weights) draws K
futures of HumanEva-I-shaped windows (the preset's seed frames, its pose vector) with ``MotionModel.sample``,
``--batch`` windows a call (B·K rows in one batched pass), in eval mode without gradients. Printed: the
seconds of one window (one call of one window, the best of three), and of ``--windows`` windows (188:
HumanEva-I's test windows) — measured whole, or, where that would pass ``--budget`` seconds, measured on the
first batches and projected (marked ``~``). Times are CPU seconds of the process (``time.process_time``,
which on shared cores measures the other jobs much less than wall time) beside wall seconds.

    python benchmarks/bench_sampling.py [--presets humaneva/dlow humaneva/humanmac-cpu ...] [--samples 50]
        [--windows 188] [--batch 16] [--budget 300] [--threads 1] [--json benchmarks/out/sampling.json]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import torch

from posecast.config import load_config
from posecast.data.datasets import get_dataset
from posecast.models import build_model

PRESETS = (
    "humaneva/dlow-vae",
    "humaneva/dlow",
    "humaneva/dlow-cpu",
    "humaneva/dlow-spl-cpu",
    "humaneva/humanmac",
    "humaneva/humanmac-cpu",
    "humaneva/humanmac-x0-cpu",
    "humaneva/humanmac-spl-cpu",
)


def _model(preset: str):
    cfg = load_config(preset)
    model = build_model(cfg.model, skeleton=get_dataset(cfg.data.dataset).skeleton, rep=cfg.data.representation)
    return cfg, model.eval()


def _timed(fn) -> tuple[float, float]:
    """(CPU seconds of the process, wall seconds) of one call of ``fn``."""
    cpu, wall = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - cpu, time.perf_counter() - wall


@torch.no_grad()
def bench_preset(preset: str, *, samples: int, windows: int, batch: int, budget: float) -> dict:
    cfg, model = _model(preset)
    shape = (batch, cfg.data.seed_frames, model.feature_size)  # (B, Ts, D)
    seed = 0.3 * torch.randn(shape, generator=torch.Generator().manual_seed(0))
    frames = cfg.data.target_frames
    generator = torch.Generator().manual_seed(0)
    model.sample(seed[:1], frames, samples, generator=generator)  # warm-up
    one = min(_timed(lambda: model.sample(seed[:1], frames, samples, generator=generator)) for _ in range(3))
    calls = -(-windows // batch)
    cpu = wall = 0.0
    done = 0
    for _ in range(calls):
        c, w = _timed(lambda: model.sample(seed, frames, samples, generator=generator))
        cpu, wall, done = cpu + c, wall + w, done + 1
        if done < calls and wall * calls / done > budget:  # project the rest from the batches timed
            break
    scale = calls / done
    return {
        "preset": preset,
        "samples": samples,
        "sampler_steps": cfg.model.humanmac.ddim_steps if cfg.model.backbone == "humanmac" else None,
        "one_window_cpu_s": one[0],
        "one_window_wall_s": one[1],
        "windows": windows,
        "batch": batch,
        "all_windows_cpu_s": cpu * scale,
        "all_windows_wall_s": wall * scale,
        "projected": done < calls,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=list(PRESETS))
    parser.add_argument("--samples", type=int, default=50)
    parser.add_argument("--windows", type=int, default=188, help="HumanEva-I's test windows")
    parser.add_argument("--batch", type=int, default=16, help="windows a sample() call")
    parser.add_argument("--budget", type=float, default=300.0, help="wall seconds before the rest is projected")
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--json", default="benchmarks/out/sampling.json")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    rows = [
        bench_preset(p, samples=args.samples, windows=args.windows, batch=args.batch, budget=args.budget)
        for p in args.presets
    ]
    print(f"{torch.get_num_threads()} torch threads; K = {args.samples}; {args.windows} windows, {args.batch} a call")
    print(f"{'preset':<28} {'steps':>5} {'1 window cpu s':>15} {'wall s':>7} {'all cpu s':>10} {'wall s':>8}")
    for r in rows:
        mark = "~" if r["projected"] else " "
        print(
            f"{r['preset']:<28} {r['sampler_steps'] or '':>5} {r['one_window_cpu_s']:>15.3f} "
            f"{r['one_window_wall_s']:>7.3f} {mark}{r['all_windows_cpu_s']:>9.1f} {mark}{r['all_windows_wall_s']:>7.1f}"
        )
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"threads": torch.get_num_threads(), "results": rows}, indent=1))


if __name__ == "__main__":
    main()
