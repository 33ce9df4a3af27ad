# RNN-SPL on CMU-Mocap 3D joints (cmu-3d-8, LTD's protocol): the 25 position joints in metres of LTD units.
base: cmu/rnn-spl
data:
  representation: xyz
  normalization: std
eval:
  protocol: cmu-3d-8
