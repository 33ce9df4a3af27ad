"""Time and peak memory of the stochastic metrics alone (APD, ADE, FDE, MMADE, MMFDE with the multimodal sets)
on a synthetic set of Human3.6M's size, beside DLow's own evaluation loop on the same predictions.

    python benchmarks/bench_stochastic_metrics.py [--windows 5168 --samples 50 --frames 100 --joints 16]
    python benchmarks/bench_stochastic_metrics.py --dlow-eval EVAL_PY [--dlow-python PY] [--no-joint]
    python benchmarks/bench_stochastic_metrics.py --humaneva ../shared/datasets/humaneva15/data_3d_humaneva15.npz

Each side runs in its own process under ``/usr/bin/time`` (wall seconds, peak RSS) and also reports the
wall and CPU seconds spent in the metric code alone (the synthetic predictions are made outside the timed
part; on a shared machine the CPU seconds are the fairer comparison). posecast runs on ``--threads``
torch threads (1 by default, as DLow's numpy loop); ``--no-joint`` leaves out posecast's per-joint variants,
so that both sides compute the same five metrics.
``--dlow-eval`` is Khrylx/DLow's ``motion_pred/eval.py`` (fetched into a scratch folder, never part of this
repository): its function definitions are executed as written — ``get_multimodal_gt`` and
``compute_stats`` with ``compute_diversity``, ``compute_ade``, ``compute_fde``, ``compute_mmade``,
``compute_mmfde`` and its per-window loop — with the model call (``get_prediction``) and the data
iterator replaced by the synthetic windows and predictions, and its ``AverageMeter`` by one that
records each window's value, so both sides' per-window numbers are compared. It needs numpy and scipy
only (``--dlow-python``, e.g. a system python3 with scipy; posecast does not depend on scipy).

The synthetic set: sequences of smooth motion around a few prototype poses, cut by DLow's window rule
(start frames every t_his), so the multimodal sets have a spread of sizes; predictions are each
window's true future plus K random-walk offsets from a fixed bank, drawn chunk by chunk from the seed
(never all N·K in memory). ``--humaneva FILE`` uses the real 188 HumanEva-I test windows instead, with K
synthetic samples (15 → 60 frames, 14 joints), as the humaneva-dlow protocol cuts them (the file prepared into a
temporary store).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.abspath(__file__)


def synthetic_windows(args) -> tuple[np.ndarray, np.ndarray]:
    """(N, D) last observed poses and (N, T, D) futures, float32, of DLow-rule windows over smooth sequences."""
    rng = np.random.default_rng(args.seed)
    d, total = 3 * args.joints, args.history + args.frames
    prototypes = rng.normal(0, 0.3, (8, d))
    per = np.full(60, args.windows // 60)
    per[: args.windows % 60] += 1
    last, future = [], []
    for s, count in enumerate(per):
        length = count * args.history + total  # range(0, L − total, t_his) gives `count` starts
        t = np.arange(length)[:, None] / 50.0
        base = prototypes[s % 8] + rng.normal(0, 0.09, d)
        freq, phase = rng.uniform(0.05, 0.5, (3, d)), rng.uniform(0, 2 * np.pi, (3, d))
        seq = base + rng.uniform(0.02, 0.07) * np.sin(2 * np.pi * freq[:, None] * t[None] + phase[:, None]).sum(0)
        windows = seq[np.arange(0, length - total, args.history)[:, None] + np.arange(total)]
        last.append(windows[:, args.history - 1])
        future.append(windows[:, args.history :])
    return np.concatenate(last).astype(np.float32), np.concatenate(future).astype(np.float32)


class Predictions:
    """K samples a window: its future plus random-walk offsets from a fixed bank (the same for any chunking)."""

    def __init__(self, future: np.ndarray, samples: int, seed: int, bank: int = 257):
        rng = np.random.default_rng(seed + 1)
        n, t, d = future.shape
        self.future, self.samples = future, samples
        self.bank = np.cumsum(rng.normal(0, 0.012, (bank, t, d)), axis=1).astype(np.float32)  # (B, T, D)
        self.seconds = self.cpu = 0.0  # spent making predictions (not metric time)

    def __call__(self, ids: np.ndarray) -> np.ndarray:
        begin, cpu = time.perf_counter(), time.process_time()
        rows = (ids[:, None] * self.samples + np.arange(self.samples)) % len(self.bank)  # (n, K)
        pred = self.future[ids][:, None] + self.bank[rows]  # (n, K, T, D) float32
        self.seconds += time.perf_counter() - begin
        self.cpu += time.process_time() - cpu
        return pred


def run_posecast(args) -> dict:
    import torch

    from posecast.metrics.multimodal import average, multimodal_sets
    from posecast.metrics.stochastic import StochasticScorer, augmented_futures, window_metrics

    torch.set_num_threads(args.threads)
    last, future = _humaneva(args.humaneva) if args.humaneva else synthetic_windows(args)
    make = Predictions(future, args.samples, args.seed)
    scored = args.limit or len(future)
    begin, cpu = time.perf_counter(), time.process_time()
    sets = multimodal_sets(last, threshold=0.5)
    if args.limit:  # the first windows only (their sets reach all): the kernel the scorer runs
        augmented = augmented_futures(future)
        parts = [
            window_metrics(make(ids), ids, targets=future, sets=sets, augmented=augmented, joint=not args.no_joint)
            for ids in _chunks(scored, args.chunk)
        ]
        values = {name: torch.cat([part[name] for part in parts]) for name in parts[0]}
    else:
        scorer = StochasticScorer(future, sets, joint=not args.no_joint)
        for ids in _chunks(scored, args.chunk):
            scorer.add(ids, make(ids))
        values = scorer.per_window()
    seconds, cpu = time.perf_counter() - begin - make.seconds, time.process_time() - cpu - make.cpu
    sizes = sets.sizes[:scored]
    tables = {rule: average(values, sizes, rule=rule).as_dict() for rule in ("all", "skip-singletons")}
    sizes = sets.sizes.double()
    np.save(args.out, np.stack([values[m].numpy() for m in ("apd", "ade", "fde", "mmade", "mmfde")], 1))
    return {
        "metric_seconds": seconds,
        "metric_cpu_seconds": cpu,
        "prediction_seconds": make.seconds,
        "threads": torch.get_num_threads(),
        "windows": scored,
        "set_sizes": {
            "mean": float(sizes.mean()),
            "median": float(sizes.median()),
            "max": float(sizes.max()),
            "singletons": int(len(sets.singletons)),
        },  # fmt: skip
        "tables": tables,
    }


def _chunks(count: int, size: int):
    for start in range(0, count, size):
        yield np.arange(start, min(start + size, count))


def _humaneva(path: str) -> tuple[np.ndarray, np.ndarray]:
    """The last observed poses (188, 42) and futures (188, 60, 42) of humaneva-dlow's test windows, as the protocol
    cuts them (the file prepared into a temporary store)."""
    from posecast.data.prepare import prepare
    from posecast.evaluation.samples import protocol_samples
    from posecast.evaluation.stochastic_scoring import scored_windows

    with tempfile.TemporaryDirectory() as folder:
        store = os.path.join(folder, "store")
        prepare("humaneva", raw=path, out=store, progress=False)
        windows = scored_windows(protocol_samples(store, "humaneva-dlow"))
    return windows.seed[:, -1].numpy(), windows.target.numpy()


class _Recorder:
    """DLow's ``AverageMeter`` interface (update, val, avg), keeping every value."""

    def __init__(self):
        self.values, self.val, self.avg, self.sum, self.count = [], 0.0, 0.0, 0.0, 0

    def update(self, val, n=1):
        self.values.append(float(val))
        self.val, self.sum, self.count = val, self.sum + val * n, self.count + n
        self.avg = self.sum / self.count


def run_dlow(args) -> dict:
    import ast
    import logging
    from types import SimpleNamespace

    with open(args.dlow_eval) as f:
        tree = ast.parse(f.read())
    keep = [node for node in tree.body if isinstance(node, ast.FunctionDef)]
    imports = "import csv\nimport numpy as np\nfrom scipy.spatial.distance import pdist, squareform\n"
    ns: dict = {}
    exec(imports, ns)
    exec(compile(ast.Module(body=keep, type_ignores=[]), args.dlow_eval, "exec"), ns)

    last, future = _humaneva(args.humaneva) if args.humaneva else synthetic_windows(args)
    make = Predictions(future, args.samples, args.seed)
    n, t, d = future.shape
    # DLow's data: (1, t_his + t_pred, 1 + J, 3) windows with a root joint; only the last observed pose and
    # the future enter its metrics, so the other observed frames repeat the last one.
    current = {"i": -1}

    class Dataset:
        count = n  # all windows for the multimodal sets; --limit of them for the metrics loop

        def iter_generator(self, step):
            for i in range(self.count):
                current["i"] = i
                seq = np.concatenate([np.repeat(last[i][None], args.history, 0), future[i]])  # (t_his + T, D)
                yield np.concatenate([np.zeros((1, args.history + t, 1, 3), np.float32),
                                      seq.reshape(1, args.history + t, d // 3, 3)], axis=2)  # fmt: skip

    def get_prediction(data, algo, sample_num, num_seeds=1, concat_hist=True):
        return make(np.array([current["i"]])).astype(np.float64)  # DLow samples in float64: (1, K, T, D)

    result_dir = tempfile.mkdtemp()
    logger = logging.getLogger("dlow")
    logger.addHandler(logging.NullHandler())
    meters = []

    def recorder():
        meters.append(_Recorder())
        return meters[-1]

    ns.update(
        dataset=Dataset(), get_prediction=get_prediction, AverageMeter=recorder, algos=["dlow"], t_his=args.history,
        cfg=SimpleNamespace(t_his=args.history, nk=args.samples, result_dir=result_dir), logger=logger,
        args=SimpleNamespace(num_seeds=1, multimodal_threshold=0.5),
    )  # fmt: skip
    begin, cpu = time.perf_counter(), time.process_time()
    ns["traj_gt_arr"] = ns["get_multimodal_gt"]()
    ns["dataset"].count = args.limit or n
    with open(os.devnull, "w") as devnull:
        stdout, sys.stdout = sys.stdout, devnull  # its loop prints six lines a window
        try:
            ns["compute_stats"]()
        finally:
            sys.stdout = stdout
    seconds, cpu = time.perf_counter() - begin - make.seconds, time.process_time() - cpu - make.cpu
    values = np.stack([m.values for m in meters], 1)  # its order: Diversity, ADE, FDE, MMADE, MMFDE
    np.save(args.out, values)
    return {
        "metric_seconds": seconds,
        "metric_cpu_seconds": cpu,
        "prediction_seconds": make.seconds,
        "windows": args.limit or n,
    }


def _child(side: str, args, python: str) -> tuple[dict, float, int]:
    out = os.path.join(args.workdir, f"{side}.npy")
    chosen = {k.replace("_", "-"): v for k, v in vars(args).items() if v not in (None, False) and k != "child"}
    flags = [f"--{k}" if v is True else f"--{k}={v}" for k, v in chosen.items()]
    command = ["/usr/bin/time", "-f", "%e %M", python, HERE, f"--child={side}", *flags, f"--out={out}"]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.path.join(os.path.dirname(HERE), "..", "src"),
                                                        os.environ.get("PYTHONPATH", "")]))  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, env=env)
    if done.returncode:
        raise SystemExit(f"{side} failed:\n{done.stderr[-3000:]}")
    wall, rss_kb = re.findall(r"([0-9.]+) ([0-9]+)\s*$", done.stderr)[-1]
    return json.loads(done.stdout.strip().splitlines()[-1]), float(wall), int(rss_kb)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--windows", type=int, default=5168)
    parser.add_argument("--samples", type=int, default=50)
    parser.add_argument("--history", type=int, default=25)
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--joints", type=int, default=16)
    parser.add_argument("--chunk", type=int, default=64, help="windows a chunk (posecast)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--limit", type=int, default=None, help="score only the first windows (a quick estimate)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (DLow's loop runs on one)")
    parser.add_argument("--no-joint", action="store_true", help="posecast without its per-joint variants (DLow's set)")
    parser.add_argument("--humaneva", default=None, help="the staged HumanEva-I npz: its 188 test windows instead")
    parser.add_argument("--dlow-eval", default=None, help="Khrylx/DLow's motion_pred/eval.py: time its loop beside")
    parser.add_argument("--dlow-python", default=None, help="interpreter with numpy and scipy for --dlow-eval")
    parser.add_argument("--workdir", default=None)
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--out", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(run_posecast(args) if args.child == "posecast" else run_dlow(args)))
        return
    if args.humaneva:
        args.history, args.frames, args.joints, args.windows = 15, 60, 14, 188
    args.workdir = args.workdir or tempfile.mkdtemp(prefix="bench-stochastic-")
    print(f"load {os.getloadavg()[0]:.2f} at start, {os.cpu_count()} cores, {time.strftime('%Y-%m-%d %H:%M')}")
    print(f"command: {' '.join(sys.argv)}")
    ours, wall, rss = _child("posecast", args, sys.executable)
    print(
        f"posecast{' (no per-joint variants)' if args.no_joint else ''}: {ours['windows']} windows × K={args.samples} "
        f"× {args.frames} frames × {args.joints} joints, "
        f"{ours['threads']} threads: metrics {ours['metric_seconds']:.2f} s wall, "
        f"{ours['metric_cpu_seconds']:.2f} s CPU "
        f"(+ {ours['prediction_seconds']:.2f} s making predictions), process {wall:.2f} s wall, "
        f"peak RSS {rss / 1024:.0f} MiB; |M_i| {ours['set_sizes']}"
    )
    for rule, table in ours["tables"].items():
        print(
            f"  {rule}: " + ", ".join(f"{k} {v:.6f}" if isinstance(v, float) else f"{k} {v}" for k, v in table.items())
        )
    if not args.dlow_eval:
        return
    theirs, wall_d, rss_d = _child("dlow", args, args.dlow_python or sys.executable)
    print(
        f"DLow eval.py loop: metrics {theirs['metric_seconds']:.2f} s wall, {theirs['metric_cpu_seconds']:.2f} s CPU "
        f"(+ {theirs['prediction_seconds']:.2f} s making "
        f"predictions), process {wall_d:.2f} s wall, peak RSS {rss_d / 1024:.0f} MiB"
    )
    a, b = np.load(os.path.join(args.workdir, "posecast.npy")), np.load(os.path.join(args.workdir, "dlow.npy"))
    diff = np.abs(a - b).max(0)
    print(
        "largest per-window difference (APD, ADE, FDE, MMADE, MMFDE): " + ", ".join(f"{x:.1e}" for x in diff) + "; "
        f"speed-up of the metric time {theirs['metric_seconds'] / ours['metric_seconds']:.1f}× (wall), "
        f"{theirs['metric_cpu_seconds'] / ours['metric_cpu_seconds']:.1f}× (CPU)"
    )


if __name__ == "__main__":
    main()
