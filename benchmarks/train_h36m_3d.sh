#!/usr/bin/env bash
# Rotation and positions models of H3.6M in millimetres (issue #7): h36m/rnn-spl trained with the budget of
# the earlier RESULTS run (1,200 steps, validation every 50), then scored on the SRNN protocols and the
# 3D-joint protocols; optionally h36m3d/rnn-spl (positions) with the same budget.
#
#   benchmarks/train_h36m_3d.sh [OUT] [PRESET ...]     (default PRESETs: h36m/rnn-spl)
#
# OUT (default benchmarks/out/h36m_3d) receives store/, one run folder per preset and eval_<preset>_<protocol>.json.
# Environment: H36M_RAW (default ../shared/datasets/h36m_expmap), STEPS (default 1200), OMP_NUM_THREADS.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-benchmarks/out/h36m_3d}
shift || true
PRESETS=("${@:-h36m/rnn-spl}")
RAW=${H36M_RAW:-../shared/datasets/h36m_expmap}
STEPS=${STEPS:-1200}
STORE="$OUT/store"
[ -f "$STORE/index.json" ] || python -m posecast prepare h36m --raw "$RAW" --out "$STORE" --no-progress

for PRESET in "${PRESETS[@]}"; do
    RUN="$OUT/${PRESET//\//-}"
    if [ -f "$RUN/checkpoints/last.pt" ]; then       # a killed run continues where its last checkpoint stood
        python -m posecast train --resume "$RUN" "train.max_steps=$STEPS" --no-progress
    else
        START=$(date +%s)
        python -m posecast train "$PRESET" "train.max_steps=$STEPS" train.validate_every=50 train.checkpoint_every=50 \
            --data "$STORE" --out "$RUN" --no-progress
        echo "$PRESET: training took $(( $(date +%s) - START )) s"
    fi
    for PROTOCOL in h36m-srnn h36m-256 h36m-3d-256 h36m-3d-8; do
        python -m posecast evaluate "$RUN" --protocol "$PROTOCOL" --data "$STORE" \
            --json "$OUT/eval_${PRESET//\//-}_$PROTOCOL.json" > /dev/null 2>&1 \
            || echo "$PRESET: $PROTOCOL does not apply (a positions model scores only the 3D protocols)"
    done
done
for BASELINE in zero-velocity constant-velocity; do
    for PROTOCOL in h36m-srnn h36m-256 h36m-3d-256 h36m-3d-8; do
        python -m posecast baseline "$BASELINE" --protocol "$PROTOCOL" --data "$STORE" --json "$OUT/eval_${BASELINE}_$PROTOCOL.json" > /dev/null 2>&1
    done
done
