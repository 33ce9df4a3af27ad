# RNN-SPL on H3.6M (Table 6): rotation matrices, sparse SPL with 64 units a joint, one GRU 1024.
model:
  backbone: rnn
  head: spl
  rnn:
    cell: gru
    hidden: 1024
    num_layers: 1
    embed: 256
    input_dropout: 0.1
  spl:
    variant: sparse
    tree: kinematic
    hidden: 64
data:
  dataset: h36m
  representation: rotmat
  normalization: variance   # protocol: docs/representations.md#normalization (channels with variance < 1e-4 get 1)
  seed_frames: 50           # 2 s at 25 fps
  target_frames: 25         # 1 s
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
  protocol: h36m-srnn
