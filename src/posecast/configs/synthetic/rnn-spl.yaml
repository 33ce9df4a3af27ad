# A tiny RNN-SPL for tests and the demo, on a store made by posecast.data.synthetic (SMPL, 60 fps).
model:
  backbone: rnn
  head: spl
  rnn:
    cell: gru
    hidden: 32
    num_layers: 1
    embed: 16
    input_dropout: 0.1
  spl:
    variant: sparse
    hidden: 8
data:
  dataset: synthetic
  representation: rotmat
  normalization: std       # the paper's variance quirk (docs/representations.md) learns slowly on small data
  seed_frames: 20
  target_frames: 10
  batch_size: 8
train:
  loss: joint_wise
  lr: 1.0e-2
  decay: staircase
  decay_rate: 0.98
  decay_every: 1000
  clip: 1.0
  max_steps: 60
  validate_every: 20
  checkpoint_every: 20
  patience: 5
  log_every: 10
eval:
  protocol: amass-spl
  validation_frames: 10
