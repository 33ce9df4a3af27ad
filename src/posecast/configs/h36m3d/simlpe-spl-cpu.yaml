# siMLPe-SPL on a 2-core CPU within an hour: h36m3d/simlpe-spl with the budget of h36m3d/simlpe-cpu; OMP_NUM_THREADS=1.
base: h36m3d/simlpe-spl
data:
  batch_size: 64
train:
  max_steps: 12000
  lr_milestones: [9000]
  checkpoint_every: 500
