# Seq2seq-dropout-SPL on AMASS (Table 5).
base: amass/seq2seq-spl
model:
  seq2seq:
    variant: dropout
    input_dropout: 0.1
