# siMLPe on a 2-core CPU within an hour: h36m3d/simlpe with batch 64 and 12,000 steps (lr drop at 9,000); OMP_NUM_THREADS=1.
base: h36m3d/simlpe
data:
  batch_size: 64                # ~0.10-0.20 s a step on one core of the 2-core machine (benchmarks/RESULTS.md)
train:
  max_steps: 12000
  lr_milestones: [9000]         # the full recipe's drop at 75% of the steps (30,000 of 40,000)
  checkpoint_every: 500
