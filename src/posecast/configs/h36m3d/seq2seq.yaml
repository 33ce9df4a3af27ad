# Seq2seq (Martinez et al.) on H3.6M 3D joints: h36m/seq2seq on the 22 joints' positions.
base: h36m/seq2seq
data:
  representation: xyz
  normalization: std
eval:
  protocol: h36m-3d-256
