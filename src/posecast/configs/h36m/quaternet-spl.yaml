# QuaterNet-SPL on H3.6M: quaternions without normalization, two GRU 1000, sparse SPL 128,
# Euler loss, learning rate and teacher forcing decayed once an epoch, gradient clip 0.1 (docs/models/spl.md#quaternet).
# The per-epoch rates are Pavllo et al.'s H3.6M ones (lr ×0.999, teacher forcing ×0.995), not the
# 0.96 / 0.98 the SPL authors tuned on AMASS (appendix §8.1): an epoch is one window from each
# training sequence (as in Pavllo's code), 3 steps for H3.6M's 180 sequences against AMASS's 123,
# so the AMASS rates would leave lr ×1e-6 and teacher forcing ×0.001 by the first validation.
model:
  backbone: quaternet
  head: spl
  quaternet:
    cell: gru
    hidden: 1000
    num_layers: 2
    teacher_forcing_ratio: 1.0
    teacher_forcing_decay: 0.995  # Pavllo et al. (H3.6M)
    norm_penalty: 0.01
  spl:
    variant: sparse
    tree: kinematic
    hidden: 128
data:
  dataset: h36m
  representation: quat
  normalization: none       # protocol: docs/representations.md#normalization
  seed_frames: 50
  target_frames: 25
  batch_size: 64
train:
  loss: euler
  lr: 1.0e-3
  decay: epoch
  decay_rate: 0.999          # Pavllo et al. (H3.6M); AMASS uses 0.96
  clip: 0.1
  validate_every: 1000
eval:
  protocol: h36m-srnn
