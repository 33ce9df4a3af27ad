# RNN on H3.6M 3D joints: h36m3d/rnn-spl with the plain output layer Linear(960)-ReLU-Linear(66) and MSE.
base: h36m3d/rnn-spl
model:
  head: dense
  dense:
    hidden: 960
train:
  loss: mse
