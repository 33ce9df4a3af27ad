# RNN-SPL-random (Table 7): the SPL follows a random tree instead of the kinematic chain.
base: amass/rnn-spl
model:
  spl:
    tree: random
    tree_seed: 0
