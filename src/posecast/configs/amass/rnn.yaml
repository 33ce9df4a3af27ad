# RNN on AMASS (Table 5): the RNN-SPL setup with the plain output layer Linear(960)-ReLU-Linear(N) and MSE.
base: amass/rnn-spl
model:
  head: dense
  dense:
    hidden: 960
train:
  loss: mse
