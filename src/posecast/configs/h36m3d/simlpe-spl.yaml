# siMLPe-SPL on H3.6M 3D joints: siMLPe with fc_out replaced by a sparse SPL over the 22 joints, on the decoded frames.
base: h36m3d/simlpe
model:
  head: spl
  spl_variant: sparse           # each joint reads its parent's prediction (nearest predicted ancestor)
  spl_tree: kinematic
  spl_hidden: 64                # Table 4's H3.6M setting
  simlpe_head_on: frames        # after the IDCT: one context vector a future frame (see models/simlpe.py)
