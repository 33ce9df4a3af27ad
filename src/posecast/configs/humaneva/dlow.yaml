# DLow stage 2 on HumanEva-I, the authors' recipe (docs/models/dlow.md): the mapping to 50 latents on the frozen VAE
# of stage 1, 7,289,344 parameters; Adam 1e-4, 32 observations × 50 samples, 500 epochs of 1,000 windows, the
# schedule of stage 1. Name the stage-1 run: posecast train humaneva/dlow train.init_from=runs/dlow-vae ...
base: humaneva/dlow-vae
model:
  dlow:
    stage: dlow
    samples: 50                 # K
    lambda_j: 50                # the diversity term's weight and distance scale on HumanEva-I
    scale: 20
data:
  batch_size: 32                # observations a step, 50 futures each
train:
  init_from: ""                 # the stage-1 run folder or checkpoint: give train.init_from=RUN
  lr: 1.0e-4
  steps_per_epoch: 31           # 1,000 windows // 32
  max_steps: 15500              # 500 epochs
  validate_every: 3100
