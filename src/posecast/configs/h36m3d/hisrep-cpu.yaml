# h36m3d/hisrep on one CPU core in ≤ 10 minutes of training (OMP_NUM_THREADS=1): batch 16 (the authors' 32 halved),
# 150 steps (batch 32 took 4.8-8.6 s a step on one thread of the shared dev machine, bench_train_throughput.py;
# batch 16 about half),
# no decay within them, validated once at the end (S11, 4 rounds).
base: h36m3d/hisrep
data:
  batch_size: 16
train:
  max_steps: 150
  validate_every: 0
  checkpoint_every: 50
  log_every: 10
