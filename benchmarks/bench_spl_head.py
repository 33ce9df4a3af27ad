"""Forward + backward time of the SPL head against the plain head and a naive per-joint loop.

    python benchmarks/bench_spl_head.py [--device cpu|cuda] [--threads 1] [--repeats 10]

Setting of the paper's AMASS RNN-SPL: batch 64, 144 frames, context 1024, SMPL's 15 major joints
in rotation matrices (M = 9), SPL dense with 64 units a joint; the plain head is Linear(960)-ReLU-
Linear(135). The gradient flows into the context too, as it does in a model. Goal: SPL ≤ 1.5× plain.
"""

from __future__ import annotations

import argparse
import time

import torch
from torch import nn

from posecast.models.heads import DenseHead, SPLHead, spl_inputs
from posecast.skeleton import get_skeleton


class NaiveSPL(nn.Module):
    """The obvious implementation: one MLP call per joint, in an order where inputs come first."""

    def __init__(self, head: SPLHead):
        super().__init__()
        self.inputs, self.joint_size = head.inputs, head.joint_size
        self.layers = nn.ModuleList()
        for k in range(head.num_joints):
            w1, b1, w2, b2 = (t.detach().clone() for t in head.joint_layers(k))
            first, second = nn.Linear(w1.shape[1], w1.shape[0]), nn.Linear(w2.shape[1], w2.shape[0])
            first.weight.data, first.bias.data, second.weight.data, second.bias.data = w1, b1, w2, b2
            self.layers.append(nn.Sequential(first, nn.ReLU(), second))
        self.order = sorted(range(head.num_joints), key=lambda k: _depth(self.inputs, k))

    def forward(self, context: torch.Tensor) -> torch.Tensor:
        out: dict[int, torch.Tensor] = {}
        for k in self.order:
            out[k] = self.layers[k](torch.cat([context, *(out[i] for i in self.inputs[k])], dim=-1))
        return torch.cat([out[k] for k in range(len(self.inputs))], dim=-1)


def _depth(inputs, k: int) -> int:
    return 1 + max((_depth(inputs, i) for i in inputs[k]), default=-1)


def make_pass(head: nn.Module, context: torch.Tensor):
    """One forward + backward pass of ``head`` (gradient into the context too), as a closure."""
    grad = torch.randn_like(head(context).detach())

    def once() -> None:
        head(context).backward(grad)
        head.zero_grad(set_to_none=True)
        context.grad = None

    return once


def time_passes(passes: dict, *, repeats: int, cuda: bool) -> dict[str, tuple[float, float]]:
    """(min, median) seconds of each pass; rounds interleave the passes so load on a shared machine
    hits all of them alike, and the minimum is the least disturbed run."""
    for once in passes.values():  # warm-up
        once()
        once()
    times: dict[str, list[float]] = {name: [] for name in passes}
    for _ in range(repeats):
        for name, once in passes.items():
            if cuda:
                torch.cuda.synchronize()
            start = time.perf_counter()
            once()
            if cuda:
                torch.cuda.synchronize()
            times[name].append(time.perf_counter() - start)
    return {name: (min(t), sorted(t)[len(t) // 2]) for name, t in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--threads", type=int, default=0, help="torch CPU threads (0: torch's default)")
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--frames", type=int, default=144)
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    skeleton = get_skeleton("smpl")
    size, hidden, context_size = 9, 64, 1024
    out_size = skeleton.num_major * size
    context = torch.randn(args.batch, args.frames, context_size, device=args.device, requires_grad=True)

    passes = {"plain": make_pass(DenseHead(context_size, out_size, hidden=960).to(args.device), context)}
    for variant in ("dense", "sparse"):
        inputs = spl_inputs(skeleton.major_parents, variant=variant)
        spl = SPLHead(context_size, inputs=inputs, joint_size=size, hidden=hidden).to(args.device)
        naive = NaiveSPL(spl).to(args.device)
        with torch.no_grad():
            torch.testing.assert_close(naive(context), spl(context), rtol=1e-4, atol=1e-4)
        passes[f"spl-{variant}"] = make_pass(spl, context)
        passes[f"naive-{variant}"] = make_pass(naive, context)
    results = time_passes(passes, repeats=args.repeats, cuda=context.is_cuda)

    print(
        f"device={args.device} threads={torch.get_num_threads()} batch={args.batch} frames={args.frames} "
        f"context={context_size} joints={skeleton.num_major} M={size} H={hidden} repeats={args.repeats}"
    )
    base_min, base_median = results["plain"]
    print(f"{'head':>13}  {'min ms':>9} {'× plain':>8}  {'median ms':>9} {'× plain':>8}")
    for name, (best, median) in results.items():
        print(f"{name:>13}  {best * 1e3:9.2f} {best / base_min:8.2f}  {median * 1e3:9.2f} {median / base_median:8.2f}")


if __name__ == "__main__":
    main()
