# h36m3d/ltd on one CPU core in ≤ 10 minutes (OMP_NUM_THREADS=1): the authors' batch 16, 200 steps (~1 s a step on
# the shared 2-core machine; benchmarks/RESULTS.md), no decay within them, validation once at the end.
base: h36m3d/ltd
train:
  max_steps: 200
  validate_every: 0
  checkpoint_every: 50
  log_every: 10
