# h36m3d/hisrep on one CPU core in ≤ 10 minutes of training (OMP_NUM_THREADS=1): batch 16 (the authors' 32 halved),
# 150 steps (~4 s a step at batch 16 on one thread of the shared dev machine, benchmarks/bench_train_throughput.py),
# no decay within them, validated once at the end (S11, 4 rounds).
base: h36m3d/hisrep
data:
  batch_size: 16
train:
  max_steps: 150
  validate_every: 0
  checkpoint_every: 50
  log_every: 10
