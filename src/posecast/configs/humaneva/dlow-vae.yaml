# DLow stage 1 on HumanEva-I, the authors' recipe (docs/models/dlow.md): the conditional VAE, 717,174 parameters;
# Adam 1e-3, batch 64, 500 epochs of 1,000 windows, the rate constant for 100 epochs then linear decay. Then humaneva/dlow.
model:
  backbone: dlow
  head: linear                  # d_out: Linear(200 → 42), the authors' output layer
  dlow:
    stage: vae
    beta: 0.01                  # the KL weight on HumanEva-I (0.1 on Human3.6M)
data:
  dataset: humaneva
  representation: xyz           # the 14 scored joints, root subtracted and dropped, metres (D = 42)
  normalization: none
  seed_frames: 15               # t_his → t_pred at 60 Hz
  target_frames: 60
  batch_size: 64
  windows: independent          # a uniform subject, sequence, start, each window on its own (DLow's loader)
  time_reversal: 0              # no augmentation
train:
  loss: none                    # the model's own objective (its extra_loss) is the whole loss
  lr: 1.0e-3
  decay: linear                 # ×(1 − max(0, e − 100)/401) at epoch e
  lr_constant_epochs: 100
  lr_epochs: 500
  steps_per_epoch: 15           # 1,000 windows // 64
  max_steps: 7500               # 500 epochs
  weight_decay: 0
  clip: 0                       # the authors do not clip
  validate_every: 1500          # watched only (best-of-10 ADE on the training windows): the authors keep their last epoch
  restore_best: false
  patience: 0
  checkpoint_every: 500
  log_every: 50
eval:
  protocol: humaneva-dlow       # validated on the training windows (K = 10), tested at K = 50
