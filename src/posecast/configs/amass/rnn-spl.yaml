# RNN-SPL on AMASS (Tables 5 and 7): rotation matrices, dense SPL with 64 units a joint, one LSTM 1024.
model:
  backbone: rnn
  head: spl
  rnn:
    cell: lstm
    hidden: 1024
    num_layers: 1
    embed: 256
    input_dropout: 0.1
  spl:
    variant: dense
    tree: kinematic
    hidden: 64
data:
  dataset: amass
  representation: rotmat
  normalization: variance   # protocol: docs/representations.md#normalization — SPL divides by the variance
  seed_frames: 120          # 2 s at 60 fps
  target_frames: 24         # 400 ms
  batch_size: 64
train:
  loss: joint_wise
  lr: 1.0e-3
  decay: staircase
  decay_rate: 0.98
  decay_every: 1000
  clip: 1.0
  validate_every: 1000
eval:
  protocol: amass-spl
