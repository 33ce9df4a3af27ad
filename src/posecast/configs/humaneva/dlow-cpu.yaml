# DLow stage 2 on one CPU core: humaneva/dlow with 4 observations × 50 a step for 3,000 steps (the authors' 32 × 50 for
# 15,500), constant for 20% then linear decay; ~0.30 CPU s a step: ~16 min. train.init_from=RUN of humaneva/dlow-vae-cpu.
base: humaneva/dlow
data:
  batch_size: 4
train:
  steps_per_epoch: 30           # 100 epochs of 30 steps
  lr_epochs: 100
  lr_constant_epochs: 20
  max_steps: 3000
  validate_every: 1000
