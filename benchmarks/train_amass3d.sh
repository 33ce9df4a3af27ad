#!/usr/bin/env bash
# AMASS 3D joints (docs/protocols/mpjpe.md#amass-3d-and-3dpw-3d) on a 2-core CPU: the staged ACCAD subset stands
# in for the papers' eight training sub-datasets and BMLrub (its train/ and test/ folders become the train and test
# splits), so the numbers are not the published ones. Zero- and constant-velocity on amass-3d's windows, then amass3d/simlpe-cpu and
# amass3d/simlpe-spl-cpu, 2 seeds each, two runs side by side (one torch thread each). Each run is one training
# continued with --resume to each step count of STEPS; after each segment its *last* weights (no selection: the
# stand-in validates on its test split) are scored on amass-3d: the learning curve.
#
#   benchmarks/train_amass3d.sh [OUT]      (environment: ACCAD_RAW, STEPS="250 500 1000 … 4000", SEEDS="1 2", BUDGET=2700)
#
# BUDGET: wall seconds a run may take (training and its evaluations); a segment that would pass it is
# stopped and not reported, and the run ends there (a loaded machine reaches fewer steps).
#
# Prints one line a segment: preset, seed, steps, wall seconds, MPJPE at 80 / 400 / 1000 ms.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-benchmarks/out/amass3d}
RAW=${ACCAD_RAW:-../shared/datasets/amass_accad_body66}
read -r -a STEPS <<< "${STEPS:-250 500 1000 1500 2000 2500 3000 4000}"
read -r -a SEEDS <<< "${SEEDS:-1 2}"
BUDGET=${BUDGET:-2700}
STORE="$OUT/store"
export OMP_NUM_THREADS=1
mkdir -p "$OUT"
[ -f "$STORE/index.json" ] || python -m posecast prepare amass-3d --raw "$RAW" --out "$STORE" \
    --train-sets train --test-sets test --no-progress
for BASELINE in zero-velocity constant-velocity; do
    python -m posecast baseline "$BASELINE" --protocol amass-3d --data "$STORE" --json "$OUT/eval_$BASELINE.json"
done

curve() {  # preset seed
    local preset=$1 seed=$2 run="$OUT/${1//\//-}-seed$2" start k left
    start=$(date +%s)
    for k in "${STEPS[@]}"; do
        left=$(( start + BUDGET - $(date +%s) ))
        [ "$left" -gt 0 ] || break
        if [ -f "$run/checkpoints/last.pt" ]; then
            timeout "$left" python -m posecast train --resume "$run" --no-progress "train.max_steps=$k" > /dev/null || break
        else
            timeout "$left" python -m posecast train "$preset" --data "$STORE" --out "$run" --no-progress \
                "train.seed=$seed" "train.max_steps=$k" > /dev/null || break
        fi
        left=$(( start + BUDGET - $(date +%s) ))
        [ "$left" -gt 0 ] || break
        timeout "$left" python -m posecast evaluate "$run/checkpoints/last.pt" --protocol amass-3d --data "$STORE" \
            --json "$run/eval/curve-$k.json" > /dev/null || break
        python - "$run/eval/curve-$k.json" "$preset" "$seed" "$k" "$(( $(date +%s) - start ))" <<'PY'
import json, sys
r, (preset, seed, steps, wall) = json.load(open(sys.argv[1])), sys.argv[2:]
ms = r["at_ms"]
print(f"{preset} seed {seed} steps {steps:>4} wall {wall:>4} s  MPJPE 80 ms {ms['80']['mpjpe']:6.1f}  "
      f"400 ms {ms['400']['mpjpe']:6.1f}  1000 ms {ms['1000']['mpjpe']:6.1f}", flush=True)
PY
    done
}

for SEED in "${SEEDS[@]}"; do
    curve amass3d/simlpe-cpu "$SEED" &
    curve amass3d/simlpe-spl-cpu "$SEED" &
    wait
done
