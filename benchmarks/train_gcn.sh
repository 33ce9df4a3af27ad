#!/usr/bin/env bash
# The GCN line on CPU (issue #16): the CPU recipes of LTD, HisRepItself and their SPL variants on the H3.6M
# store, each scored on h36m-3d-256 and h36m-3d-8 (11 actions in ../shared/datasets), SEEDS seeds each.
#
#   nice benchmarks/train_gcn.sh [OUT] [PRESET ...]  (default: h36m3d/{ltd,ltd-spl,hisrep,hisrep-spl}-cpu)
#
# OUT (default benchmarks/out/gcn) receives store/ (unless STORE is given), one run folder per preset and seed
# (its log.jsonl is the learning curve) and eval_<preset>_s<seed>_<protocol>.json.
# Environment: STORE, H36M_RAW (default ../shared/datasets/h36m_expmap), SEEDS (default "1"), STEPS (overrides the
# presets' train.max_steps, for a machine slower than one free core), OMP_NUM_THREADS=1.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-benchmarks/out/gcn}
shift || true
PRESETS=("$@")
[ ${#PRESETS[@]} -gt 0 ] || PRESETS=(h36m3d/ltd-cpu h36m3d/ltd-spl-cpu h36m3d/hisrep-cpu h36m3d/hisrep-spl-cpu)
RAW=${H36M_RAW:-../shared/datasets/h36m_expmap}
STORE=${STORE:-$OUT/store}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
mkdir -p "$OUT"
[ -f "$STORE/index.json" ] || python -m posecast prepare h36m --raw "$RAW" --out "$STORE" --no-progress

for SEED in ${SEEDS:-1}; do
    for PRESET in "${PRESETS[@]}"; do
        NAME="${PRESET//\//-}_s$SEED"
        RUN="$OUT/$NAME"
        if [ ! -f "$RUN/checkpoints/best.pt" ]; then
            START=$(date +%s)
            python -m posecast train "$PRESET" "train.seed=$SEED" ${STEPS:+"train.max_steps=$STEPS"} --data "$STORE" --out "$RUN" --no-eval --no-progress
            echo "$NAME: training took $(( $(date +%s) - START )) s"
        fi
        for PROTOCOL in h36m-3d-8 h36m-3d-256; do  # the cheap one first (88 windows, 2816)
            python -m posecast evaluate "$RUN" --protocol "$PROTOCOL" --data "$STORE" \
                --json "$OUT/eval_${NAME}_$PROTOCOL.json" > "$OUT/eval_${NAME}_$PROTOCOL.txt" 2>&1 \
                || echo "$NAME: $PROTOCOL failed: $(tail -1 "$OUT/eval_${NAME}_$PROTOCOL.txt")"
        done
        echo "$NAME: done $(date -u +%H:%M:%S)"
    done
done
