"""Training throughput of the paper's presets on this machine, and the FLOP rate it achieves.

For each preset: the time of full training steps (forward, the preset's loss, backward, gradient clip,
Adam) on random normalized batches of the preset's shape, the FLOPs of one step counted by
``torch.utils.flop_counter.FlopCounterMode`` (forward + backward), and the achieved GFLOP/s as a
fraction of a float32 matrix-multiply peak measured in the same run (2048² products: the best of ten
before and after the presets, of three after every round; "of peak" is against the best of all of them).
Times are CPU seconds of this thread (``time.thread_time``; on a CPU device), the best of ``--repeats``
rounds of ``--steps`` steps: on shared cores wall time measures the other jobs, CPU time much less so.
Wall seconds are printed beside them. The host's clock drifts too (the development CPU's peak read 59 to
91 GFLOP/s within an hour), moving step and peak together: "beside" is the median over the rounds of each
round's rate against the peak measured right after it.

FlopCounterMode has no formula for the fused ``aten.lstm`` kernel (a GRU on CPU decomposes into
counted matrix products), so recurrent layers it does not see are counted analytically:
``2·G·H·(I + H)`` per layer, frame and sample forward (G = 4 gates for LSTM, 3 for GRU) and twice that
backward. Layer norms, batch norms, tanh, dropout and Adam are not counted (no matrix products).

``--profile N`` prints, per preset, the N operators that take the most CPU in one step (torch.profiler,
self time) and the share of matrix products (mm, addmm, bmm, convolutions) in the step: what keeps the
rest from the peak. ``--compile`` also times the step of ``torch.compile(model)`` (the first, compiling
step excluded; its compile time printed).

    python benchmarks/bench_train_throughput.py [--presets h36m3d/simlpe h36m3d/hisrep h36m3d/ltd h36m/rnn-spl]
        [--steps 5] [--repeats 3] [--batch B] [--threads 1] [--profile 8] [--compile] [--device cpu]
        [--json benchmarks/out/train_throughput.json]

``--batch`` defaults to each preset's own batch size (RNNs 64, siMLPe 256, LTD 16, HisRepItself 32).
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import statistics
import time
from pathlib import Path

import torch
from torch.utils import flop_counter
from torch.utils.flop_counter import FlopCounterMode

from posecast.config import load_config
from posecast.models import build_model
from posecast.training.losses import LOSSES

try:  # the trainer's optimizer (the fused kernel where there is one)
    from posecast.training.trainer import _adam
except ImportError:  # an older tree (--compare with git archive): the plain Adam it trained with

    def _adam(model, *, lr, weight_decay):
        return torch.optim.Adam(model.parameters(), lr=lr, weight_decay=weight_decay)


DEFAULT_PRESETS = ("h36m3d/simlpe", "h36m3d/hisrep", "h36m3d/ltd", "h36m/rnn-spl")
MATMUL_OPS = ("aten::mm", "aten::addmm", "aten::addmm_", "aten::bmm", "aten::baddbmm", "aten::mkldnn_convolution",
              "aten::convolution_backward", "aten::_convolution", "aten::linear")  # fmt: skip


def matmul_peak(device: torch.device, *, size: int = 2048, repeats: int = 10) -> float:
    """GFLOP/s of a square float32 matrix product (the best of ``repeats``), in this thread's CPU time
    on a CPU device, else in wall time."""
    a, b = torch.randn(size, size, device=device), torch.randn(size, size, device=device)
    clock = _clock(device)
    best = float("inf")
    for _ in range(repeats):
        _sync(device)
        t0 = clock()
        a @ b
        _sync(device)
        best = min(best, clock() - t0)
    return 2 * size**3 / best / 1e9


def _clock(device: torch.device):
    return time.thread_time if device.type == "cpu" else time.perf_counter


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _setup(preset: str, *, batch: int | None, device: torch.device):
    cfg = load_config(preset)
    skeleton = "h36m" if cfg.data.dataset == "h36m" else "smpl"
    batch = batch or cfg.data.batch_size
    model = build_model(cfg.model, skeleton=skeleton, rep=cfg.data.representation).to(device)
    seed = torch.randn(batch, cfg.data.seed_frames, model.feature_size, device=device)
    target = torch.randn(batch, cfg.data.target_frames, model.feature_size, device=device)
    loss_name = model.default_loss if cfg.train.loss == "auto" else cfg.train.loss
    loss_fn = functools.partial(LOSSES[loss_name], joint_size=model.joint_size)
    optimizer = _adam(model, lr=cfg.train.lr, weight_decay=cfg.train.weight_decay)  # the trainer's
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


def _addmm_in_place(*args, **kwargs) -> int:
    """FLOPs of ``addmm_``: those of ``addmm`` (the registry's formula takes the tensors)."""
    return flop_counter.flop_registry[torch.ops.aten.addmm](*args, **kwargs)


_addmm_in_place._get_raw = True  # FlopCounterMode: already takes the op's arguments, not their shapes


def _count_flops(model, data, loss_fn, optimizer, clip: float) -> int:
    # in-place products (``addmm_``: siMLPe's block stack accumulates its weight gradients) count as addmm
    counter = FlopCounterMode(display=False, custom_mapping={torch.ops.aten.addmm_: _addmm_in_place})
    calls, handles = _rnn_calls(model)
    with counter:  # one step, counted (also the warm-up)
        _step(model, data, loss_fn, optimizer, clip)
    for handle in handles:
        handle.remove()
    return counter.get_total_flops() + sum(_rnn_flops(m, shape) for m, shape in calls if not _counted(m))


def _time_steps(
    model, data, loss_fn, optimizer, clip: float, *, steps: int, repeats: int, device
) -> tuple[float, float, list[tuple[float, float]]]:
    """(best CPU or device seconds a step, best wall seconds a step, [(seconds a step, matmul peak)] a round)
    over ``repeats`` rounds of ``steps``; each round's peak is measured right after it (:func:`matmul_peak`)."""
    clock, best, best_wall, rounds = _clock(device), float("inf"), float("inf"), []
    for _ in range(repeats):
        _sync(device)
        t0, w0 = clock(), time.perf_counter()
        for _ in range(steps):
            _step(model, data, loss_fn, optimizer, clip)
        _sync(device)
        seconds = (clock() - t0) / steps
        best, best_wall = min(best, seconds), min(best_wall, (time.perf_counter() - w0) / steps)
        rounds.append((seconds, matmul_peak(device, repeats=3)))
    return best, best_wall, rounds


def _profile(model, data, loss_fn, optimizer, clip: float, top: int) -> dict:
    """The ``top`` operators by self CPU time in one step, and the share of the matrix products."""
    from torch.profiler import profile

    with profile() as prof:
        _step(model, data, loss_fn, optimizer, clip)
    events = [e for e in prof.key_averages() if e.self_cpu_time_total > 0]
    total = sum(e.self_cpu_time_total for e in events)
    events.sort(key=lambda e: -e.self_cpu_time_total)
    matmul = sum(e.self_cpu_time_total for e in events if e.key in MATMUL_OPS)
    return {
        "matmul_share": matmul / total,
        "top": [{"op": e.key, "share": e.self_cpu_time_total / total, "calls": e.count} for e in events[:top]],
    }


def bench_preset(preset: str, *, args, device: torch.device, peak: float) -> dict:
    cfg, model, data, loss_fn, optimizer = _setup(preset, batch=args.batch, device=device)
    batch = data[0].shape[0]
    model.train()
    load = os.getloadavg()[0]
    flops = _count_flops(model, data, loss_fn, optimizer, cfg.train.clip)
    seconds, wall, rounds = _time_steps(
        model, data, loss_fn, optimizer, cfg.train.clip, steps=args.steps, repeats=args.repeats, device=device
    )
    row = {
        "preset": preset,
        "batch": batch,
        "frames": cfg.data.seed_frames + cfg.data.target_frames,
        "parameters": sum(p.numel() for p in model.parameters()),
        "step_s": seconds,
        "step_wall_s": wall,
        "samples_per_s": batch / seconds,
        "gflop_per_step": flops / 1e9,
        "gflop_per_s": flops / seconds / 1e9,
        "fraction_of_matmul_peak": flops / seconds / 1e9 / peak,
        "round_peaks": [round_peak for _, round_peak in rounds],
        # each round against the peak measured right after it: steady where the host's clock drifts
        "fraction_beside": statistics.median(flops / s / 1e9 / round_peak for s, round_peak in rounds),
        "load": load,
    }
    if args.profile:
        row["profile"] = _profile(model, data, loss_fn, optimizer, cfg.train.clip, args.profile)
    if args.compile:
        row.update(_compiled(cfg, model, data, loss_fn, optimizer, args=args, device=device, flops=flops, peak=peak))
    return row


def _compiled(cfg, model, data, loss_fn, optimizer, *, args, device, flops: int, peak: float) -> dict:
    compiled = torch.compile(model)
    t0 = time.perf_counter()
    _step(compiled, data, loss_fn, optimizer, cfg.train.clip)  # compiles
    compile_s = time.perf_counter() - t0
    seconds, _, _ = _time_steps(
        compiled, data, loss_fn, optimizer, cfg.train.clip, steps=args.steps, repeats=args.repeats, device=device
    )
    return {"compiled_step_s": seconds, "compile_s": compile_s, "compiled_fraction": flops / seconds / 1e9 / peak}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=list(DEFAULT_PRESETS))
    parser.add_argument("--steps", type=int, default=5, help="steps a timing round")
    parser.add_argument("--repeats", type=int, default=3, help="timing rounds; the best is kept")
    parser.add_argument("--batch", type=int, default=None, help="default: each preset's data.batch_size")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--profile", type=int, default=0, metavar="N", help="print the N costliest operators")
    parser.add_argument("--compile", action="store_true", help="also time torch.compile(model)")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--json", default="benchmarks/out/train_throughput.json")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    device = torch.device(args.device)
    peak_before = matmul_peak(device)
    rows = [bench_preset(p, args=args, device=device, peak=peak_before) for p in args.presets]
    peak_after = matmul_peak(device)
    peak = max(peak_before, peak_after, *(p for row in rows for p in row["round_peaks"]))
    for row in rows:  # every fraction against the best peak of the run
        row["fraction_of_matmul_peak"] = row["gflop_per_s"] / peak
        if "compiled_step_s" in row:
            row["compiled_fraction"] = row["gflop_per_step"] / row["compiled_step_s"] / peak
    clock = "CPU" if device.type == "cpu" else "wall"
    print(
        f"device {device}, {torch.get_num_threads()} threads, float32 matmul peak {peak:.1f} GFLOP/s "
        f"(the best of the run; before {peak_before:.1f}, after {peak_after:.1f}; {clock} time), "
        f"load {os.getloadavg()[0]:.2f}"
    )
    print(
        f"{'preset':<20} {'batch':>5} {'params':>10} {'step s':>8} {'wall s':>8} {'samples/s':>10} "
        f"{'GFLOP/step':>11} {'GFLOP/s':>8} {'of peak':>8} {'beside':>7} {'load':>5}"
    )
    for r in rows:
        print(
            f"{r['preset']:<20} {r['batch']:>5} {r['parameters']:>10,} {r['step_s']:>8.3f} {r['step_wall_s']:>8.3f} "
            f"{r['samples_per_s']:>10.1f} {r['gflop_per_step']:>11.2f} {r['gflop_per_s']:>8.1f} "
            f"{r['fraction_of_matmul_peak']:>8.1%} {r['fraction_beside']:>7.1%} {r['load']:>5.1f}"
        )
        if "compiled_step_s" in r:
            print(
                f"{'  torch.compile':<20} {'':>5} {'':>10} {r['compiled_step_s']:>8.3f} {'':>8} {'':>10} {'':>11} "
                f"{r['gflop_per_step'] / r['compiled_step_s']:>8.1f} {r['compiled_fraction']:>8.1%}  "
                f"(compiling: {r['compile_s']:.1f} s wall)"
            )
    for r in rows:
        if "profile" in r:
            prof = r["profile"]
            print(f"\n{r['preset']}: matrix products {prof['matmul_share']:.0%} of the step's CPU")
            for op in prof["top"]:
                print(f"  {op['op']:<45} {op['share']:>6.1%}  {op['calls']:>5} calls")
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
