# LTD on H3.6M 3D joints (h36m-3d-8): 10 seed frames padded to 35, DCT of 35, a 12-stage graph network; 2,555,275 parameters.
# Epochs as steps: every 35-frame window of subjects 1, 6, 7, 8, 9 (146,373 at 25 fps) in batches of 16 = 9,148 steps.
model:
  backbone: ltd
  head: linear                  # the authors' gc7, a graph convolution back to 35 coefficients
  ltd:
    input_frames: 10
    output_frames: 25
    dct_n: 35
    hidden: 256
    stages: 12
    dropout: 0.5
    scale: 1000.0               # metres → the authors' mm inside the network (BatchNorm is scale-sensitive)
data:
  dataset: h36m
  representation: xyz
  normalization: none
  seed_frames: 10
  target_frames: 25
  batch_size: 16
  windows: all                  # every 35-frame window, stride 1, shuffled each epoch (LTD's loader)
train:
  loss: position                # mean joint distance over all 35 frames (metres; the authors' mm / 1000)
  lr: 5.0e-4
  decay: staircase              # ×0.96 every 2 epochs (LTD decays after epochs 2, 4, …: one epoch later)
  decay_rate: 0.96
  decay_every: 18296
  clip: 0.001                   # --max_norm 1 on the authors' mm loss = 0.001 on the loss in metres
  max_steps: 457400             # 50 epochs
  validate_every: 9148          # once an epoch on subject 11; the best epoch is kept (ckpt_best)
  checkpoint_every: 9148
  patience: 0
  log_every: 500
eval:
  protocol: h36m-3d-8
