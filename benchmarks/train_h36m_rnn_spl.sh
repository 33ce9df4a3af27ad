#!/usr/bin/env bash
# A real H3.6M training of h36m/rnn-spl (Table 6's RNN-SPL row), then its SRNN evaluation.
#
#   benchmarks/train_h36m_rnn_spl.sh [OUT] [KEY=VALUE ...]
#
# OUT (default benchmarks/out/h36m_rnn_spl) receives store/ (the prepared data), run/ (config.yaml,
# log.jsonl, checkpoints/, eval/h36m-srnn.json) and eval_h36m-256.json. Extra arguments are config
# overrides, e.g. a smoke run: train.max_steps=300 train.validate_every=100 train.checkpoint_every=100
# Environment: H36M_RAW (default ../shared/datasets/h36m_expmap), NPROC (torchrun processes, default 1).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-benchmarks/out/h36m_rnn_spl}
shift || true
RAW=${H36M_RAW:-../shared/datasets/h36m_expmap}
NPROC=${NPROC:-1}
STORE="$OUT/store"
RUN="$OUT/run"

if [ ! -f "$STORE/index.json" ]; then
    python -m posecast prepare h36m --raw "$RAW" --out "$STORE"
fi

if [ -f "$RUN/checkpoints/last.pt" ]; then     # a killed run continues where its last checkpoint stood
    TRAIN=(train --resume "$RUN" "$@")
else
    TRAIN=(train h36m/rnn-spl "$@" --data "$STORE" --out "$RUN")
fi
START=$(date +%s)
if [ "$NPROC" -gt 1 ]; then
    torchrun --standalone --nproc_per_node "$NPROC" -m posecast "${TRAIN[@]}"
else
    python -m posecast "${TRAIN[@]}"
fi
echo "training took $(( $(date +%s) - START )) s"

# The 8-sample SRNN protocol (Table 6) and the 256-sample sampler of later work.
python -m posecast evaluate "$RUN" --protocol h36m-srnn --data "$STORE" --json "$OUT/eval_h36m-srnn.json"
python -m posecast evaluate "$RUN" --protocol h36m-256 --data "$STORE" --json "$OUT/eval_h36m-256.json"
