# RNN on H3.6M: the RNN-SPL setup with the plain output layer Linear(960)-ReLU-Linear(N) and MSE.
base: h36m/rnn-spl
model:
  head: dense
  dense:
    hidden: 960
train:
  loss: mse
