# RNN-SPL-random (Table 6): the SPL follows a random tree instead of the kinematic chain.
base: h36m/rnn-spl
model:
  spl_tree: random
  spl_tree_seed: 0
