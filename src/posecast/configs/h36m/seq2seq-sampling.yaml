# Seq2seq-sampling (Martinez et al.) on H3.6M.
base: h36m/seq2seq
model:
  seq2seq:
    variant: sampling
    input_dropout: 0.0
