# Seq2seq-sampling-SPL on AMASS (Table 5).
base: amass/seq2seq-spl
model:
  seq2seq:
    variant: sampling
    input_dropout: 0.0
