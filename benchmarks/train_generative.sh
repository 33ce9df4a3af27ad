#!/usr/bin/env bash
# The generative CPU recipes on HumanEva-I (docs/models/dlow.md, docs/models/humanmac.md): DLow (both stages) and
# DLow-SPL, HumanMAC, HumanMAC-x0 and HumanMAC-SPL, SEEDS each, in two lanes side by side (one torch thread each).
# Each run is one training continued with --resume to every step count of its stages; after each stage its last
# weights (the EMA copy for HumanMAC) are kept as RUN/stages/step-K.pt, the points of the learning curve. The runs keep
# their last weights (no selection), as the authors do.
#
#   benchmarks/train_generative.sh train [OUT]    train every run (environment: HUMANEVA_RAW, SEEDS="1 2" for DLow,
#                                                 MAC_SEEDS for HumanMAC (default SEEDS), and the step counts of the
#                                                 stages: VAE_STAGES, MAP_STAGES, DIFF_STAGES; defaults the full
#                                                 recipes)
#   benchmarks/train_generative.sh score-lane [OUT]   one scoring lane, e.g. beside a training still running
#   benchmarks/train_generative.sh stages PRESET SEED "STEPS" [OUT]   one run's stages (a HumanMAC run, or a run
#                                                 continued to more steps; log lines on stdout)
#   benchmarks/train_generative.sh score [OUT]    score every stage on humaneva-dlow at K = 50 (both rules) into
#                                                 RUN/eval/curve-K.json; the baselines into OUT/eval_<name>.json
#
# A lane logs one line a finished stage (preset, seed, steps, wall seconds) to OUT/lane-*.log.
set -euo pipefail
cd "$(dirname "$0")/.."
WHAT=${1:?train, stages or score}
if [ "$WHAT" = stages ]; then
    ONE=("${2:?preset}" "${3:?seed}" "${4:?step counts}")
    OUT=${5:-benchmarks/out/generative}
else
    OUT=${2:-benchmarks/out/generative}
fi
RAW=${HUMANEVA_RAW:-../shared/datasets/humaneva15}
read -r -a SEEDS <<< "${SEEDS:-1 2}"
read -r -a MAC_SEEDS <<< "${MAC_SEEDS:-${SEEDS[*]}}"
STORE="$OUT/store"
export OMP_NUM_THREADS=1
mkdir -p "$OUT"
[ -f "$STORE/index.json" ] || python -m posecast prepare humaneva --raw "$RAW" --out "$STORE" --no-progress

run_name() { echo "$OUT/${1//\//-}-seed$2"; }

stages() {  # preset seed "steps…" [init-from run]: train to each step count, keep each stage's weights
    local preset=$1 seed=$2 run start k
    run=$(run_name "$1" "$2")
    read -r -a steps <<< "$3"
    start=$(date +%s)
    mkdir -p "$run/stages"
    for k in "${steps[@]}"; do
        [ -f "$run/stages/step-$k.pt" ] && continue
        if [ -f "$run/checkpoints/last.pt" ]; then
            python -m posecast train --resume "$run" --no-progress "train.max_steps=$k" > /dev/null
        else
            python -m posecast train "$preset" --data "$STORE" --out "$run" --no-progress "train.seed=$seed" \
                "train.max_steps=$k" ${4:+"train.init_from=$4"} > /dev/null
        fi
        cp "$run/checkpoints/last.pt" "$run/stages/step-$k.pt"
        echo "$preset seed $seed steps $k wall $(( $(date +%s) - start )) s"
    done
}

dlow() {  # stage-1 preset, stage-2 preset, seed
    stages "$1" "$3" "${VAE_STAGES:-2500 5000 7500}"
    stages "$2" "$3" "${MAP_STAGES:-1000 2000 3000}" "$(run_name "$1" "$3")"
}

humanmac() {  # preset seed
    stages "$1" "$2" "${DIFF_STAGES:-2000 4000 6000 8000}"
}

lane_a() {  # the slower DLow pair first, then the x0 variant
    for seed in "${SEEDS[@]}"; do dlow humaneva/dlow-vae-spl-cpu humaneva/dlow-spl-cpu "$seed"; done
    for seed in "${MAC_SEEDS[@]}"; do humanmac humaneva/humanmac-x0-cpu "$seed"; done
}

lane_b() {
    for seed in "${SEEDS[@]}"; do dlow humaneva/dlow-vae-cpu humaneva/dlow-cpu "$seed"; done
    for seed in "${MAC_SEEDS[@]}"; do humanmac humaneva/humanmac-cpu "$seed"; done
    for seed in "${MAC_SEEDS[@]}"; do humanmac humaneva/humanmac-spl-cpu "$seed"; done
}

score_lane() {  # every stage not yet scored nor claimed by another lane, on humaneva-dlow at K = 50 with seed 0
    local ckpt run k
    for ckpt in "$OUT"/*-seed*/stages/step-*.pt; do
        run=$(dirname "$(dirname "$ckpt")")
        k=$(basename "$ckpt" .pt)
        k=${k#step-}
        [ -f "$run/eval/curve-$k.json" ] && continue
        mkdir -p "$run/eval"
        # a claim: another lane (score-lane beside a training) scores it; a killed lane's claim stays, remove it
        mkdir "$run/eval/curve-$k.claim" 2> /dev/null || continue
        python -m posecast evaluate "$ckpt" --protocol humaneva-dlow --data "$STORE" --seed 0 \
            --json "$run/eval/curve-$k.json" > /dev/null
        rmdir "$run/eval/curve-$k.claim"
        echo "scored $ckpt"
    done
}

score() {  # every stage of every run in two lanes, then the baselines
    score_lane &
    score_lane &
    wait
    for name in zero-velocity constant-velocity; do
        python -m posecast baseline "$name" --protocol humaneva-dlow --data "$STORE" --json "$OUT/eval_$name.json" \
            > /dev/null
    done
}

case "$WHAT" in
    train)
        lane_a > "$OUT/lane-a.log" 2>&1 &
        lane_b > "$OUT/lane-b.log" 2>&1 &
        wait
        ;;
    stages) stages "${ONE[@]}" ;;
    score-lane) score_lane ;;
    score) score ;;
    *) echo "usage: $0 train|score|score-lane [OUT], or $0 stages PRESET SEED STEPS [OUT]" >&2; exit 2 ;;
esac
