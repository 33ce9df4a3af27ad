#!/usr/bin/env bash
# Learning curve of a siMLPe CPU preset: test MPJPE (h36m-3d-256) at 400 and 1000 ms against steps.
#
#   benchmarks/simlpe_cpu_curve.sh PRESET STORE RUN [SEED] [STEPS...]
#   benchmarks/simlpe_cpu_curve.sh h36m3d/simlpe-cpu /tmp/h36m-store runs/curve-simlpe 1 1000 2000 4000 6000 9000 12000
#
# One run, continued with --resume to each step count in turn (a resumed run is bit-identical to an
# uninterrupted one, so this is a single training with test evaluations on the way; the learning-rate
# milestone of the preset stays where it is). After each segment the trainer validates on S11 and
# tests the best validated weights so far (while S11 improves at every segment, the latest ones);
# eval/curve-<steps>.json keeps each test. One torch thread (two runs side by side fill the
# 2 cores better than one run on two threads). Prints steps, wall seconds, MPJPE at 400 and 1000 ms.
set -euo pipefail
preset=$1 store=$2 run=$3 seed=${4:-1234}
shift $(( $# < 4 ? $# : 4 ))
steps=("$@")
[ ${#steps[@]} -gt 0 ] || steps=(1000 2000 4000 6000 9000 12000)
export OMP_NUM_THREADS=1
start=$(date +%s)
for k in "${steps[@]}"; do
  if [ -f "$run/checkpoints/last.pt" ]; then
    posecast train --resume "$run" --no-progress "train.max_steps=$k"
  else
    posecast train "$preset" --data "$store" --out "$run" --no-progress "train.seed=$seed" "train.max_steps=$k"
  fi
  cp "$run/eval/h36m-3d-256.json" "$run/eval/curve-$k.json"
  python - "$run/eval/curve-$k.json" "$k" "$(( $(date +%s) - start ))" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print(f"steps {sys.argv[2]:>6}  wall {sys.argv[3]:>6} s  MPJPE 400 ms {r['at_ms']['400']['mpjpe']:6.1f}  1000 ms {r['at_ms']['1000']['mpjpe']:6.1f}")
PY
done
