# siMLPe-SPL on AMASS 3D joints on a 2-core CPU: amass3d/simlpe-spl with the budget of amass3d/simlpe-cpu.
base: amass3d/simlpe-spl
data:
  batch_size: 64
train:
  max_steps: 800
  lr_milestones: [700]          # the full recipe's drop near the end (100,000 of 115,000)
  checkpoint_every: 100
