# HisRepItself on H3.6M 3D joints (h36m-3d-256): motion attention over 50 frames + the graph network; 3,415,952 parameters.
# Epochs as steps: 60-frame windows every 5 frames of subjects 1, 6, 7, 8, 9 (28,653) in batches of 32 = 895 steps.
model:
  backbone: hisrep
  head: linear                  # the authors' gc7
  hisrep:
    input_frames: 50
    out: 10
    kernel: 10
    dct_n: 20
    d_model: 256
    stages: 12
    dropout: 0.3
    scale: 1000.0               # metres → the authors' mm inside (keys ÷ 1000 there, BatchNorm)
data:
  dataset: h36m
  representation: xyz
  normalization: none
  seed_frames: 50
  target_frames: 10             # one roll-out in training; the protocol's 25 frames are 3 roll-outs
  batch_size: 32
  windows: uniform              # windows drawn uniformly over every start (skip_rate 1 of the released model)
train:
  loss: position                # mean joint distance over the last 20 frames (10 seed + 10 target), metres
  lr: 4.7766e-4                 # 5e-4 × 0.1^(1/50): the authors decay before the first epoch already
  decay: staircase
  decay_rate: 0.954993          # 0.1^(1/50) each epoch
  decay_every: 895
  clip: 10.0                    # --max_norm 10000 on the authors' mm loss = 10 on the loss in metres
  max_steps: 44750              # 50 epochs
  validate_every: 895           # once an epoch on subject 11; the best epoch is kept (ckpt_best)
  checkpoint_every: 895
  patience: 0
  log_every: 100
eval:
  protocol: h36m-3d-256
