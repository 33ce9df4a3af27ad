# RNN-SPL on H3.6M 3D joints (h36m-3d-256): h36m/rnn-spl's GRU 1024 with a sparse SPL over the 22 position
# joints' tree; each joint's MLP reads the context and its parent's predicted change of position.
base: h36m/rnn-spl
data:
  representation: xyz       # the 22 position joints in metres, root at the origin
  normalization: std        # positions: the variance quirk (docs/representations.md) would divide by ~0.01 m²
eval:
  protocol: h36m-3d-256     # train on S1, 6, 7, 8, 9, validate on S11, test on S5 (docs/protocols/mpjpe.md#splits)
