# RNN-SPL-indep. (Table 6): every joint predicted from the context alone, no parent.
base: h36m/rnn-spl
model:
  spl:
    variant: indep
