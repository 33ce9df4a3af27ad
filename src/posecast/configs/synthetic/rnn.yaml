# A tiny plain RNN (dense output layer, MSE) for tests and the demo.
base: synthetic/rnn-spl
model:
  head: dense
  dense:
    hidden: 32
train:
  loss: mse
