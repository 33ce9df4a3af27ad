# Zero-velocity on H3.6M: repeat the last seed frame; nothing to train.
base: h36m/rnn-spl
model:
  backbone: zero_velocity
train:
  max_steps: 0
