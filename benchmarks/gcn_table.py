"""The tables of benchmarks/train_gcn.sh: average MPJPE a horizon per run and protocol, and the learning curves.

python benchmarks/gcn_table.py [OUT]     (default benchmarks/out/gcn)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def main() -> None:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "benchmarks/out/gcn")
    for protocol in ("h36m-3d-256", "h36m-3d-8"):
        rows = []
        for path in sorted(out.glob(f"eval_*_{protocol}.json")):
            result = json.loads(path.read_text())
            name = path.name.removeprefix("eval_").removesuffix(f"_{protocol}.json")
            rows.append((name, result))
        if not rows:
            continue
        horizons = list(rows[0][1]["at_ms"])
        print(f"\n**{protocol}** ({rows[0][1]['n_samples']} windows; average MPJPE over the actions, mm, all joints)\n")
        print("| run | " + " | ".join(horizons) + " |")
        print("|---|" + "---|" * len(horizons))
        for name, result in rows:
            print(f"| {name} | " + " | ".join(f"{result['at_ms'][h]['mpjpe']:.1f}" for h in horizons) + " |")
    print("\n**Learning curves** (training loss: mean joint distance, m × 1000 = mm, every logged step)\n")
    for log in sorted(out.glob("*/log.jsonl")):
        lines = [json.loads(line) for line in log.read_text().splitlines()]
        curve = [(x["step"], x["loss"]) for x in lines if "loss" in x]
        best = [x["best"] for x in lines if "best" in x]
        points = ", ".join(f"{s}: {1000 * v:.1f}" for s, v in curve)
        print(f"- {log.parent.name}: {points}" + (f"; S11 validation MPJPE {best[-1]:.1f} mm" if best else ""))


if __name__ == "__main__":
    main()
