"""Training throughput of the paper's presets on this machine, and the FLOP rate it achieves.

For each preset: samples/s of full training steps (forward, joint-wise loss, backward, gradient
clip, Adam) on random normalized batches of the preset's shape, the FLOPs of one step counted by
``torch.utils.flop_counter.FlopCounterMode``, and the achieved GFLOP/s against a float32
matrix-multiply peak measured in the same run. FlopCounterMode has no formula for the fused
``aten.lstm`` kernel (a GRU on CPU decomposes into counted matrix products), so recurrent layers
it does not see are counted analytically: ``2·G·H·(I + H)`` per layer, frame and sample forward
(G = 4 gates for LSTM, 3 for GRU) and twice that backward. siMLPe (``h36m3d/simlpe``) is all
matrix products (DCT, linear layers), which FlopCounterMode counts; its layer norms are not counted.
The GCN line (``h36m3d/{ltd,ltd-spl,hisrep,hisrep-spl}``: graph convolutions, HisRep's attention
convolutions) is matrix products and convolutions, all counted; its BatchNorms and tanh are not.

    python benchmarks/bench_train_throughput.py [--presets amass/rnn-spl h36m/rnn-spl h36m3d/simlpe] [--steps 5]
        [--batch B] [--threads N] [--device cpu] [--json benchmarks/out/train_throughput.json]

``--batch`` defaults to each preset's own batch size (RNNs 64, siMLPe 256, LTD 16, HisRepItself 32).
"""

from __future__ import annotations

import argparse
import functools
import json
import time
from pathlib import Path

import torch
from torch.utils.flop_counter import FlopCounterMode

from posecast.config import load_config
from posecast.models import build_model
from posecast.training.losses import LOSSES


def matmul_peak(device: torch.device, *, size: int = 2048, repeats: int = 10) -> float:
    """GFLOP/s of a square float32 matrix product (the best of ``repeats``)."""
    a, b = torch.randn(size, size, device=device), torch.randn(size, size, device=device)
    best = float("inf")
    for _ in range(repeats):
        _sync(device)
        t0 = time.perf_counter()
        a @ b
        _sync(device)
        best = min(best, time.perf_counter() - t0)
    return 2 * size**3 / best / 1e9


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _setup(preset: str, *, batch: int, device: torch.device):
    cfg = load_config(preset)
    skeleton = "h36m" if cfg.data.dataset == "h36m" else "smpl"
    batch = batch or cfg.data.batch_size
    model = build_model(cfg.model, skeleton=skeleton, rep=cfg.data.representation).to(device)
    seed = torch.randn(batch, cfg.data.seed_frames, model.feature_size, device=device)
    target = torch.randn(batch, cfg.data.target_frames, model.feature_size, device=device)
    loss_name = model.default_loss if cfg.train.loss == "auto" else cfg.train.loss
    loss_fn = functools.partial(LOSSES[loss_name], joint_size=model.joint_size)
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.train.lr, weight_decay=cfg.train.weight_decay)
    return cfg, model, (seed, target), loss_fn, optimizer


def _rnn_calls(model) -> tuple[list, list]:
    """Forward hooks that record ``(module, input shape)`` of every recurrent layer call."""
    calls, handles = [], []
    for module in model.modules():
        if isinstance(module, torch.nn.RNNBase):
            handles.append(module.register_forward_hook(lambda m, inputs, out: calls.append((m, inputs[0].shape))))
    return calls, handles


def _counted(module: torch.nn.RNNBase) -> bool:
    """Whether FlopCounterMode sees this kind of recurrent layer's forward at all."""
    counter = FlopCounterMode(display=False)
    probe = torch.zeros(1, 2, module.input_size, device=next(module.parameters()).device)
    with counter, torch.no_grad():
        module(probe)
    return counter.get_total_flops() > 0


def _rnn_flops(module: torch.nn.RNNBase, shape) -> int:
    """Forward plus backward FLOPs of one call of a batch-first recurrent layer on ``shape`` (B, T, I)."""
    gates = {"LSTM": 4, "GRU": 3}.get(module.mode, 1)
    batch, frames, size = shape[0], shape[1], module.input_size
    forward = 0
    for _ in range(module.num_layers):
        forward += 2 * gates * module.hidden_size * (size + module.hidden_size) * batch * frames
        size = module.hidden_size
    return 3 * forward


def _step(model, batch, loss_fn, optimizer, clip: float) -> None:
    out = model(*batch)
    loss = loss_fn(out.pred, out.target) + out.extra_loss
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    if clip > 0:  # 0 = no clipping (siMLPe)
        torch.nn.utils.clip_grad_norm_(model.parameters(), clip)
    optimizer.step()


def bench_preset(preset: str, *, batch: int, steps: int, device: torch.device, peak: float) -> dict:
    cfg, model, data, loss_fn, optimizer = _setup(preset, batch=batch, device=device)
    batch = data[0].shape[0]
    model.train()
    counter = FlopCounterMode(display=False)
    calls, handles = _rnn_calls(model)
    with counter:  # one step, counted (also the warm-up)
        _step(model, data, loss_fn, optimizer, cfg.train.clip)
    for handle in handles:
        handle.remove()
    flops = counter.get_total_flops() + sum(_rnn_flops(m, shape) for m, shape in calls if not _counted(m))
    _sync(device)
    t0 = time.perf_counter()
    for _ in range(steps):
        _step(model, data, loss_fn, optimizer, cfg.train.clip)
    _sync(device)
    seconds = (time.perf_counter() - t0) / steps
    gflops = flops / seconds / 1e9
    return {
        "preset": preset,
        "batch": batch,
        "frames": cfg.data.seed_frames + cfg.data.target_frames,
        "parameters": sum(p.numel() for p in model.parameters()),
        "step_s": seconds,
        "steps_per_s": 1 / seconds,
        "samples_per_s": batch / seconds,
        "gflop_per_step": flops / 1e9,
        "gflop_per_s": gflops,
        "fraction_of_matmul_peak": gflops / peak,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--presets",
        nargs="+",
        default=[
            "amass/rnn-spl",
            "h36m/rnn-spl",
            "h36m3d/simlpe",
            "h36m3d/ltd",
            "h36m3d/ltd-spl",
            "h36m3d/hisrep",
            "h36m3d/hisrep-spl",
        ],
    )
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--batch", type=int, default=None, help="default: each preset's data.batch_size")
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--json", default="benchmarks/out/train_throughput.json")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    device = torch.device(args.device)
    peak = matmul_peak(device)
    rows = [bench_preset(p, batch=args.batch, steps=args.steps, device=device, peak=peak) for p in args.presets]
    print(f"device {device}, {torch.get_num_threads()} threads, float32 matmul peak {peak:.1f} GFLOP/s")
    print(
        f"{'preset':<20} {'batch':>5} {'params':>10} {'step s':>8} {'steps/s':>8} {'samples/s':>10} "
        f"{'GFLOP/step':>11} {'GFLOP/s':>8} {'of peak':>8}"
    )
    for r in rows:
        print(
            f"{r['preset']:<20} {r['batch']:>5} {r['parameters']:>10,} {r['step_s']:>8.3f} {r['steps_per_s']:>8.2f} "
            f"{r['samples_per_s']:>10.1f} "
            f"{r['gflop_per_step']:>11.2f} {r['gflop_per_s']:>8.1f} {r['fraction_of_matmul_peak']:>8.1%}"
        )
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        json.dumps(
            {"device": str(device), "threads": torch.get_num_threads(), "matmul_peak_gflop_s": peak, "results": rows},
            indent=1,
        )
    )


# --------------------------------------------------------------------------- the generative models (DLow, HumanMAC)
# python benchmarks/bench_train_throughput.py generative [--presets humaneva/dlow-vae ...] [--steps 5] [--repeats 2]
#     [--threads 1] [--device cpu] [--json benchmarks/out/train_throughput_generative.json]
# Full training steps of each generative preset on random batches of its shape on its dataset's skeleton (HumanEva-I
# 42 values a frame, Human3.6M 48): the model's own objective (extra_loss, the loss "none"), backward, the preset's
# clip, Adam over the trainable parameters (DLow's stage 2: the mapping), the weights' average where train.ema is on.
# Step seconds are CPU seconds of the process (time.process_time: all threads, on shared cores much steadier than
# wall time), the best of --repeats rounds; the projection is step × train.max_steps (validation not included).

GENERATIVE_PRESETS = (
    "humaneva/dlow-vae",
    "humaneva/dlow",
    "humaneva/dlow-cpu",
    "humaneva/dlow-vae-spl-cpu",
    "humaneva/dlow-spl-cpu",
    "humaneva/humanmac",
    "humaneva/humanmac-cpu",
    "humaneva/humanmac-x0-cpu",
    "humaneva/humanmac-spl-cpu",
)


def bench_generative(preset: str, *, steps: int, repeats: int, device: torch.device) -> dict:
    from posecast.data.datasets import get_dataset
    from posecast.training.ema import WeightAverage

    cfg = load_config(preset)
    skeleton = get_dataset(cfg.data.dataset).skeleton
    model = build_model(cfg.model, skeleton=skeleton, rep=cfg.data.representation).to(device).train()
    batch, size = cfg.data.batch_size, model.feature_size
    seed = 0.3 * torch.randn(batch, cfg.data.seed_frames, size, device=device)  # (B, Ts, D) metres
    target = 0.3 * torch.randn(batch, cfg.data.target_frames, size, device=device)
    trained = [p for p in model.parameters() if p.requires_grad]
    optimizer = torch.optim.Adam(trained, lr=cfg.train.lr)
    ema = WeightAverage(model, decay=cfg.train.ema) if cfg.train.ema > 0 else None  # averaging from the first step

    def step() -> None:
        loss = model(seed, target).extra_loss  # the loss "none": the model's objective is all of it
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if cfg.train.clip > 0:
            torch.nn.utils.clip_grad_norm_(trained, cfg.train.clip)
        optimizer.step()
        if ema is not None:
            ema.update(model)

    step()  # warm-up
    cpu = wall = float("inf")
    for _ in range(repeats):
        _sync(device)
        c0, w0 = time.process_time(), time.perf_counter()
        for _ in range(steps):
            step()
        _sync(device)
        cpu, wall = min(cpu, (time.process_time() - c0) / steps), min(wall, (time.perf_counter() - w0) / steps)
    return {
        "preset": preset,
        "batch": batch,
        "trained_parameters": sum(p.numel() for p in trained),
        "step_cpu_s": cpu,
        "step_wall_s": wall,
        "samples_per_cpu_s": batch / cpu,
        "max_steps": cfg.train.max_steps,
        "projected_cpu_h": cpu * cfg.train.max_steps / 3600,
    }


def generative_main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description="training throughput of the generative presets")
    parser.add_argument("--presets", nargs="+", default=list(GENERATIVE_PRESETS))
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--json", default="benchmarks/out/train_throughput_generative.json")
    args = parser.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    device = torch.device(args.device)
    rows = [bench_generative(p, steps=args.steps, repeats=args.repeats, device=device) for p in args.presets]
    print(f"device {device}, {torch.get_num_threads()} threads")
    print(
        f"{'preset':<28} {'batch':>5} {'trained':>10} {'step cpu s':>10} {'wall s':>7} {'samples/s':>9} "
        f"{'steps':>7} {'projected':>10}"
    )
    for r in rows:
        print(
            f"{r['preset']:<28} {r['batch']:>5} {r['trained_parameters']:>10,} {r['step_cpu_s']:>10.3f} "
            f"{r['step_wall_s']:>7.3f} {r['samples_per_cpu_s']:>9.1f} {r['max_steps']:>7,} "
            f"{r['projected_cpu_h']:>9.2f}h"
        )
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"device": str(device), "threads": torch.get_num_threads(), "results": rows}, indent=1))


if __name__ == "__main__":
    import sys

    generative_main(sys.argv[2:]) if sys.argv[1:2] == ["generative"] else main()
