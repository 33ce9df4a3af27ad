# RNN on CMU-Mocap: cmu/rnn-spl with the plain output layer and MSE.
base: cmu/rnn-spl
model:
  head: dense
  dense:
    hidden: 960
train:
  loss: mse
