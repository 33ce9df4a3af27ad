# HumanMAC on Human3.6M positions, the authors' recipe (docs/models/humanmac.md): 28,401,712 parameters, 8 blocks over
# 20 DCT coefficients of 125 frames; Adam 3e-4, batch 64, 1,001 epochs of 781 batches, ×0.9 at epochs 75, 150, 225,
# 275, 350, 450, the EMA (0.995) evaluated and saved; (mod_train, mod_test) = (0.8, 1.0), the authors' Human3.6M pair.
base: humaneva/humanmac
model:
  humanmac:
    coefficients: 20
    blocks: 8
    mod_train: 0.8
    mod_test: 1.0
data:
  dataset: h36m-positions
  seed_frames: 25
  target_frames: 100
train:
  max_steps: 781781             # 1,001 epochs
eval:
  protocol: h36m-dlow           # validated on the training windows (K = 10), tested at K = 50
