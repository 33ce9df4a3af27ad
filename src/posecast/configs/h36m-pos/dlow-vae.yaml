# DLow stage 1 on Human3.6M positions, the authors' recipe (docs/models/dlow.md): 725,292 parameters; Adam 1e-3,
# batch 64, 500 epochs of 5,000 windows, the rate constant for 100 epochs then linear decay. Then h36m-pos/dlow.
base: humaneva/dlow-vae
model:
  dlow:
    beta: 0.1                   # the KL weight on Human3.6M
data:
  dataset: h36m-positions
  seed_frames: 25               # 25 → 100 frames at 50 Hz; 16 scored joints (D = 48)
  target_frames: 100
train:
  steps_per_epoch: 78           # 5,000 windows // 64
  max_steps: 39000              # 500 epochs
  validate_every: 7800
  checkpoint_every: 1000
eval:
  protocol: h36m-dlow           # validated on the training windows (K = 10), tested at K = 50
