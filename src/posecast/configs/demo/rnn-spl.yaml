# The demo's RNN-SPL (`posecast demo`): small enough to train in about a minute on 2 CPU cores,
# on the synthetic SMPL store the demo writes. Windows have the amass-spl shape (120 seed + 60
# target frames at 60 fps), so the model learns to roll out the full second it is tested on.
model:
  backbone: rnn
  head: spl
  rnn:
    cell: gru
    hidden: 64
    num_layers: 1
    embed: 32
    input_dropout: 0.1
  spl:
    variant: sparse
    hidden: 32
data:
  dataset: synthetic
  representation: rotmat
  normalization: std        # the paper's variance quirk (docs/representations.md) learns slowly on small data
  seed_frames: 120
  target_frames: 60
  batch_size: 16
train:
  loss: joint_wise
  lr: 5.0e-3
  decay: staircase
  decay_rate: 0.9
  decay_every: 100
  clip: 1.0
  max_steps: 500
  validate_every: 100
  checkpoint_every: 100
  patience: 0               # a fixed budget: the best validated weights are kept anyway
  log_every: 25
  seed: 0
  num_workers: 0            # no prefetch thread: the 2 cores already run the model
  device: cpu
eval:
  protocol: amass-spl
  validation_frames: 60     # select on the whole second the test scores
