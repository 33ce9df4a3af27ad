# Seq2seq on CMU-Mocap 3D joints, LTD's protocol.
base: cmu/seq2seq
data:
  representation: xyz
  normalization: std
eval:
  protocol: cmu-3d-8
