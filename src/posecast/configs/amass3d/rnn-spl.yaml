# RNN-SPL on AMASS 3D joints (the amass-3d protocol): h36m3d/rnn-spl's GRU and sparse SPL over the 18 scored
# joints of smpl_p3d0.
base: h36m3d/rnn-spl
data:
  dataset: amass-3d
eval:
  protocol: amass-3d
