# RNN-SPL on CMU-Mocap (Li et al.'s split, cmu-euler-8): h36m/rnn-spl's model on the 26 CMU joints that move,
# 50 seed + 25 target frames at 60 Hz, scored with Li et al.'s Euler error.
base: h36m/rnn-spl
data:
  dataset: cmu
eval:
  protocol: cmu-euler-8     # CMU has no validation split: validation is the test windows (as LTD)
