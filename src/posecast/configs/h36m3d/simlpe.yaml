# siMLPe on H3.6M 3D joints (h36m-3d-256): DCT over 50 frames, 48 MLP blocks, 3 roll-outs of 10; 137,580 parameters.
model:
  backbone: simlpe
  head: linear                  # fc_out: Linear(66, 66) on each DCT coefficient row
  simlpe:
    frames: 50
    blocks: 48
    out: 10
    head_on: coefficients
data:
  dataset: h36m
  representation: xyz           # the 22 position joints in metres, root at the origin (docs/representations.md)
  normalization: none
  seed_frames: 50
  target_frames: 10             # one roll-out in training; the protocol asks for 25 (3 roll-outs)
  batch_size: 256
  windows: all                  # every 60-frame window, stride 1, reshuffled each epoch (siMLPe's loader)
  time_reversal: 0.5
train:
  loss: position_velocity       # mean L2 (m) + the same on frame-to-frame differences
  lr: 3.0e-4
  decay: piecewise
  lr_milestones: [30000]
  lr_values: [1.0e-5]
  weight_decay: 1.0e-4          # Adam's L2 term (torch.optim.Adam), as siMLPe's train.py
  clip: 0                       # siMLPe does not clip
  max_steps: 40000
  validate_every: 0             # no early stopping, no model selection: the weights after 40,000 steps
  checkpoint_every: 1000
  patience: 0
  log_every: 100
eval:
  protocol: h36m-3d-256
  validation_frames: 25
