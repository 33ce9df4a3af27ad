# Zero-velocity (Table 5): repeat the last seed frame; nothing to train.
base: amass/rnn-spl
model:
  backbone: zero_velocity
train:
  max_steps: 0
