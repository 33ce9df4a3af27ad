# RNN-SPL-reverse (Table 7): the SPL follows the kinematic chain reversed.
base: amass/rnn-spl
model:
  spl:
    tree: reverse
