# Seq2seq-dropout-SPL on H3.6M.
base: h36m/seq2seq-spl
model:
  seq2seq:
    variant: dropout
    input_dropout: 0.1
