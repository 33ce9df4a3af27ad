# The demo's plain RNN: the same backbone and budget as demo/rnn-spl with the dense output layer and
# MSE loss, so the report compares the output layers alone.
base: demo/rnn-spl
model:
  head: dense
  dense:
    hidden: 64
train:
  loss: mse
