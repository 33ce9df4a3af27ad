# h36m3d/hisrep-spl on one CPU core in ≤ 10 minutes (OMP_NUM_THREADS=1): batch 16 (the authors' 32 halved), 150 steps
# (~1.5 s a step on the shared 2-core machine; benchmarks/RESULTS.md), no decay within them, validation at the end.
base: h36m3d/hisrep-spl
data:
  batch_size: 16
train:
  max_steps: 150
  validate_every: 0
  checkpoint_every: 50
  log_every: 10
