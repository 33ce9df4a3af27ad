"""CPU seconds, wall seconds and peak memory of `posecast evaluate` / `posecast baseline`, whole process.

    python benchmarks/bench_evaluate.py [--cases simlpe:h36m-3d-256 zero-velocity:h36m-srnn ...]
        [--raw ../shared/datasets/h36m_expmap] [--weights ../shared/checkpoints/simlpe/h36m_model_40000.pth]
        [--work DIR] [--repeats 3] [--threads 1] [--compare-ref GIT_REF] [--json OUT]

A case is ``MODEL:PROTOCOL``: ``simlpe`` is the released siMLPe imported into a run folder (`posecast
import simlpe`), a baseline name (``zero-velocity``, ``constant-velocity``) runs `posecast baseline`.
The H3.6M store is prepared once under ``--work`` (default: a folder in the system's temporary
directory, never in the repository). Each run is its own process (``python -m posecast ...
--threads N``); its user + system CPU seconds and peak RSS come from ``os.wait4`` of that process,
its wall seconds from the clock, and the 1-minute load average is read before it starts.

``--compare-ref REF`` also runs the same commands on the source of an older commit (``git archive REF
src`` unpacked beside the work folder, on ``PYTHONPATH``), alternating with this tree run by run, so that
both see the same machine; it says whether the two print the same table, write the same ``--json`` bytes
(run by run), and the largest difference of their JSON numbers. On shared cores compare the best CPU
seconds (the least disturbed run), not wall. Where ``PYTHONDONTWRITEBYTECODE`` is set, every run compiles
posecast's sources (0.1–0.3 s of CPU an installed copy does not spend); it says so.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
DEFAULT_CASES = ("simlpe:h36m-3d-256", "zero-velocity:h36m-3d-256", "zero-velocity:h36m-srnn")
BASELINES = ("zero-velocity", "constant-velocity")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", default=list(DEFAULT_CASES), help="MODEL:PROTOCOL pairs")
    parser.add_argument("--raw", type=Path, default=SHARED / "datasets" / "h36m_expmap")
    parser.add_argument("--weights", type=Path, default=SHARED / "checkpoints" / "simlpe" / "h36m_model_40000.pth")
    parser.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "posecast-bench-evaluate")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--compare-ref", default=None, help="a git commit to run beside this tree")
    parser.add_argument("--json", type=Path, default=None, help="write every run's figures here")
    args = parser.parse_args()

    args.work.mkdir(parents=True, exist_ok=True)
    trees = {"this tree": REPO / "src"}
    if args.compare_ref:
        trees = {f"{args.compare_ref}": _unpack(args.compare_ref, args.work), **trees}
    store, run = _setup(args, REPO / "src")
    if sys.flags.dont_write_bytecode:  # the runs inherit it: each compiles posecast's sources (0.1-0.3 s of CPU)
        print("python writes no bytecode cache here (PYTHONDONTWRITEBYTECODE): every run compiles posecast's sources")
    runs = []
    for repeat in range(args.repeats):
        for case in args.cases:
            for label, src in trees.items():
                out = args.work / f"out-{len(runs)}.json"
                result = _time(_command(case, store=store, run=run, threads=args.threads, out=out), src)
                result.update(case=case, tree=label, repeat=repeat + 1, json=str(out))
                runs.append(result)
                print(
                    f"{case:<28} {label:<12} run {repeat + 1}: {result['cpu_s']:6.2f} s CPU "
                    f"({result['user_s']:.2f} user + {result['sys_s']:.2f} sys), {result['wall_s']:6.2f} s wall, "
                    f"peak RSS {result['peak_rss_mb']:5.0f} MiB, load {result['load']:.2f}",
                    flush=True,
                )
    _summary(runs, args.cases, list(trees))
    if args.json:
        args.json.write_text(json.dumps({"threads": args.threads, "runs": runs}, indent=1))


def _setup(args, src: Path) -> tuple[Path, Path]:
    """The H3.6M store and the imported siMLPe run, made once with this tree."""
    store, run = args.work / "h36m-store", args.work / "simlpe-run"
    if not (store / "index.json").is_file():
        _posecast(src, "prepare", "h36m", "--raw", str(args.raw), "--out", str(store))
    if any(case.split(":")[0] not in BASELINES for case in args.cases) and not (run / "config.yaml").is_file():
        _posecast(src, "import", "simlpe", str(args.weights), "--out", str(run))
    return store, run


def _posecast(src: Path, *argv: str) -> None:
    subprocess.run([sys.executable, "-m", "posecast", *argv], env=_env(src), check=True, capture_output=True)


def _command(case: str, *, store: Path, run: Path, threads: int, out: Path) -> list[str]:
    model, protocol = case.split(":")
    common = ["--protocol", protocol, "--data", str(store), "--threads", str(threads), "--json", str(out)]
    if model in BASELINES:
        return ["baseline", model, *common]
    if model != "simlpe":
        raise SystemExit(f"unknown model {model!r}: simlpe or one of {', '.join(BASELINES)}")
    return ["evaluate", str(run), *common]


def _env(src: Path) -> dict:
    return {**os.environ, "PYTHONPATH": str(src)}


def _time(argv: list[str], src: Path) -> dict:
    """Run ``python -m posecast ARGV`` with ``src`` on the path; its CPU, wall, peak RSS and output."""
    load = os.getloadavg()[0]
    begin = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-m", "posecast", *argv],
        env=_env(src),
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    stdout = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - begin
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"posecast {' '.join(argv)} failed (exit {proc.returncode}) with PYTHONPATH={src}")
    rss_kb = usage.ru_maxrss if sys.platform != "darwin" else usage.ru_maxrss / 1024  # macOS counts bytes
    return {
        "cpu_s": usage.ru_utime + usage.ru_stime,
        "user_s": usage.ru_utime,
        "sys_s": usage.ru_stime,
        "wall_s": wall,
        "peak_rss_mb": rss_kb / 1024,
        "load": load,
        "table": stdout.strip().splitlines()[:-1] if argv[0] == "evaluate" else stdout.strip().splitlines(),
    }


def _summary(runs: list[dict], cases: list[str], trees: list[str]) -> None:
    print(f"\n{'case':<28} {'tree':<12} {'best CPU s':>10} {'best wall s':>11} {'peak RSS MiB':>12}  load")
    for case in cases:
        for tree in trees:
            mine = [r for r in runs if r["case"] == case and r["tree"] == tree]
            best = min(mine, key=lambda r: r["cpu_s"])
            loads = ", ".join(f"{r['load']:.1f}" for r in mine)
            print(
                f"{case:<28} {tree:<12} {best['cpu_s']:>10.2f} {min(r['wall_s'] for r in mine):>11.2f} "
                f"{max(r['peak_rss_mb'] for r in mine):>12.0f}  {loads}"
            )
        if len(trees) == 2:
            old, new = ([r for r in runs if r["case"] == case and r["tree"] == t] for t in trees)
            same = all(o["table"] == n["table"] for o, n in zip(old, new))
            same_bytes = all(Path(o["json"]).read_bytes() == Path(n["json"]).read_bytes() for o, n in zip(old, new))
            diff = _largest_difference(
                json.loads(Path(old[0]["json"]).read_text()), json.loads(Path(new[0]["json"]).read_text())
            )
            ratio = min(r["cpu_s"] for r in old) / min(r["cpu_s"] for r in new)
            print(
                f"{'':<28} the same printed table: {'yes' if same else 'NO'}; the same JSON bytes: "
                f"{'yes' if same_bytes else 'NO'}; largest JSON difference {diff:.3g}; "
                f"CPU {ratio:.2f}x"
            )


def _largest_difference(a, b) -> float:
    """The largest absolute difference between the numbers of two JSON values of one shape (inf: other shapes)."""
    if isinstance(a, dict) and isinstance(b, dict):
        keys = (set(a) | set(b)) - {"checkpoint"}
        return max((_largest_difference(a.get(k), b.get(k)) for k in keys), default=0.0)
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return float("inf")
        return max((_largest_difference(x, y) for x, y in zip(a, b)), default=0.0)
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return abs(float(a) - float(b))
    return 0.0 if a == b else float("inf")


def _unpack(ref: str, work: Path) -> Path:
    """``git archive REF src`` unpacked under ``work``; the folder that holds its ``posecast`` package."""
    commit = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--verify", f"{ref}^{{commit}}"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    target = work / f"ref-{commit[:12]}"
    if not (target / "src" / "posecast").is_dir():
        archive = subprocess.run(
            ["git", "-C", str(REPO), "archive", "--format=tar", commit, "src"], check=True, capture_output=True
        ).stdout
        tmp = work / f".ref-{commit[:12]}.tar"
        tmp.write_bytes(archive)
        with tarfile.open(tmp) as tar:
            tar.extractall(target, filter="data")
        tmp.unlink()
    return target / "src"


if __name__ == "__main__":
    main()
