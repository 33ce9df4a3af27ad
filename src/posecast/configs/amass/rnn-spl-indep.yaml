# RNN-SPL-indep. (Table 7): every joint predicted from the context alone, no parent.
base: amass/rnn-spl
model:
  spl:
    variant: indep
