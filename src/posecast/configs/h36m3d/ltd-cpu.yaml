# h36m3d/ltd on one CPU core in ≤ 10 minutes of training (OMP_NUM_THREADS=1): the authors' batch 16, 200 steps
# (2.8-3.3 s a step on one thread of the shared dev machine, benchmarks/bench_train_throughput.py), no decay
# within them, validated once at the end (S11, 4 rounds).
base: h36m3d/ltd
train:
  max_steps: 200
  validate_every: 0
  checkpoint_every: 50
  log_every: 10
