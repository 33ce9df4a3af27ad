# RNN-SPL-random (Table 6): the SPL follows a random tree instead of the kinematic chain.
base: h36m/rnn-spl
model:
  spl:
    tree: random
    tree_seed: 0
