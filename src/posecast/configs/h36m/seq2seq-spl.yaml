# Seq2seq-SPL on H3.6M: exp-maps, one shared GRU 1024, sparse SPL 64, ground truth fed to the decoder.
model:
  backbone: seq2seq
  head: spl
  seq2seq:
    cell: gru
    hidden: 1024
    num_layers: 1
    input_dropout: 0.0
    variant: supervised
  spl:
    variant: sparse
    tree: kinematic
    hidden: 64
data:
  dataset: h36m
  representation: expmap
  normalization: variance   # protocol: docs/representations.md#normalization
  seed_frames: 50
  target_frames: 25
  batch_size: 64
train:
  loss: joint_wise
  lr: 1.0e-3
  decay: staircase
  decay_rate: 0.95
  decay_every: 1000
  clip: 1.0
  validate_every: 1000
eval:
  protocol: h36m-srnn
