# Seq2seq-dropout (Martinez et al.) on H3.6M.
base: h36m/seq2seq
model:
  seq2seq:
    variant: dropout
    input_dropout: 0.1
