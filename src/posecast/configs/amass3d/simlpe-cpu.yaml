# siMLPe on AMASS 3D joints on a 2-core CPU in a few minutes: amass3d/simlpe, batch 64, 800 steps (~0.3 s a step on one core); OMP_NUM_THREADS=1.
base: amass3d/simlpe
data:
  batch_size: 64
train:
  max_steps: 800
  lr_milestones: [700]          # the full recipe's drop near the end (100,000 of 115,000)
  checkpoint_every: 100
