# Seq2seq (Martinez et al.) on H3.6M: the original linear output layer, MSE.
base: h36m/seq2seq-spl
model:
  head: linear
train:
  loss: mse
