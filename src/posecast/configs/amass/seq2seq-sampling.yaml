# Seq2seq-sampling (Martinez et al.) on AMASS (Table 5).
base: amass/seq2seq
model:
  seq2seq:
    variant: sampling
    input_dropout: 0.0
