# Seq2seq (Martinez et al.) on AMASS (Table 5): the original linear output layer, MSE.
# The appendix mentions a hidden output layer of 960 units, but the authors' parameter count
# (4,428,845 = one LSTM 1024 on 45 exp-map inputs + Linear(45)) has none; the count wins.
base: amass/seq2seq-spl
model:
  head: linear
train:
  loss: mse
