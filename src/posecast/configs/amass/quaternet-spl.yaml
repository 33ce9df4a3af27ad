# QuaterNet-SPL on AMASS (Table 5): quaternions without normalization, two GRU 1000, sparse SPL 128,
# Euler loss, learning rate and teacher forcing decayed once an epoch, gradient clip 0.1 (docs/models/spl.md#quaternet).
model:
  backbone: quaternet
  head: spl
  quaternet:
    cell: gru
    hidden: 1000
    num_layers: 2
    teacher_forcing_ratio: 1.0
    teacher_forcing_decay: 0.98
    norm_penalty: 0.01
  spl:
    variant: sparse
    tree: kinematic
    hidden: 128
data:
  dataset: amass
  representation: quat
  normalization: none       # protocol: docs/representations.md#normalization — QuaterNet uses no normalization
  seed_frames: 120
  target_frames: 24
  batch_size: 64
train:
  loss: euler
  lr: 1.0e-3
  decay: epoch
  decay_rate: 0.96
  clip: 0.1
  validate_every: 1000
eval:
  protocol: amass-spl
