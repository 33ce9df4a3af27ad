# siMLPe-SPL on AMASS 3D joints on a 2-core CPU: amass3d/simlpe-spl with the budget of amass3d/simlpe-cpu.
base: amass3d/simlpe-spl
data:
  batch_size: 64
train:
  max_steps: 2000
  lr_milestones: [1750]
  checkpoint_every: 250
