# Seq2seq-sampling-SPL on H3.6M.
base: h36m/seq2seq-spl
model:
  seq2seq:
    variant: sampling
    input_dropout: 0.0
