# DLow stage 2 on Human3.6M positions, the authors' recipe (docs/models/dlow.md): 7,291,648 parameters; Adam 1e-4,
# 32 observations × 50 samples, 500 epochs of 1,000 windows. Name the stage-1 run: train.init_from=runs/h36m-dlow-vae
base: h36m-pos/dlow-vae
model:
  dlow:
    stage: dlow
    samples: 50
    lambda_j: 25                # the diversity term's weight and distance scale on Human3.6M
    scale: 100
data:
  batch_size: 32
train:
  init_from: ""                 # the stage-1 run folder or checkpoint: give train.init_from=RUN
  lr: 1.0e-4
  steps_per_epoch: 31           # 1,000 windows // 32
  max_steps: 15500
  validate_every: 3100
