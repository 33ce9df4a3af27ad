# Seq2seq-dropout (Martinez et al.) on AMASS (Table 5).
base: amass/seq2seq
model:
  seq2seq:
    variant: dropout
    input_dropout: 0.1
