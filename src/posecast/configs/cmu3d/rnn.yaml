# RNN on CMU-Mocap 3D joints: cmu3d/rnn-spl with the plain output layer and MSE.
base: cmu3d/rnn-spl
model:
  head: dense
  dense:
    hidden: 960
train:
  loss: mse
