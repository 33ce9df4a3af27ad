# HumanMAC on HumanEva-I, the authors' recipe (docs/models/humanmac.md): a DCT-space transformer denoiser of 14,451,754
# parameters, 1,000 cosine-schedule steps, DDIM with 100 steps and masked completion; Adam 3e-4, batch 64, 501 epochs
# of 781 batches, ×0.9 at epochs 75, 150, 225, 275, 350, 450, the EMA (0.995) of the weights evaluated and saved.
model:
  backbone: humanmac
  head: linear                  # the zero-initialised output Linear(512 → 42)
  humanmac:
    coefficients: 10
    blocks: 4
    width: 512
    ffn: 1024
    heads: 8
    dropout: 0.2
    steps: 1000
    ddim_steps: 100
    # (mod_train, mod_test): the probabilities that a training batch / a sample index keeps the condition. A
    # setting to sweep on HumanEva-I, not a constant: (1.0, 0.5) here; with mod_test 1.0 the APD collapses (0.673,
    # HumanMAC issue #6), and whether mod_train 0.8 is also needed is open (issues #6, #7). Sweep
    # model.humanmac.mod_train=0.8 and model.humanmac.mod_test=1.0 and report the pair.
    mod_train: 1.0
    mod_test: 0.5
    target: noise
    augment: true               # a turn about the vertical axis, x and y negated, each with p 0.5 a batch
    vertical: z
data:
  dataset: humaneva
  representation: xyz           # the 14 scored joints, root subtracted and dropped, metres (D = 42)
  normalization: none
  seed_frames: 15
  target_frames: 60
  batch_size: 64
  windows: independent          # DLow's loader, which HumanMAC copies
  time_reversal: 0
train:
  loss: none                    # the denoiser's MSE is the model's own objective
  lr: 3.0e-4
  decay: piecewise              # ×0.9 at epochs 75, 150, 225, 275, 350, 450 (781 steps each)
  lr_milestones: [58575, 117150, 175725, 214775, 273350, 351450]
  lr_values: [2.7e-4, 2.43e-4, 2.187e-4, 1.9683e-4, 1.77147e-4, 1.594323e-4]
  steps_per_epoch: 781          # 50,000 windows // 64
  max_steps: 391281             # 501 epochs
  ema: 0.995
  ema_start: 2000               # a plain copy for the first 2,000 updates
  weight_decay: 0
  clip: 0
  validate_every: 78100         # every 100 epochs, as the authors compute their statistics; watched only
  restore_best: false
  patience: 0
  checkpoint_every: 7810
  log_every: 781
eval:
  protocol: humaneva-dlow       # validated on the training windows (K = 10), tested at K = 50
