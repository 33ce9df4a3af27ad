# RNN-SPL-reverse (Table 6): the SPL follows the kinematic chain reversed.
base: h36m/rnn-spl
model:
  spl:
    tree: reverse
