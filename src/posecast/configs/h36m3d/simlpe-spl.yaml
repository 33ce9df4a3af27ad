# siMLPe-SPL on H3.6M 3D joints: siMLPe with fc_out replaced by a sparse SPL over the 22 joints, on the decoded frames.
base: h36m3d/simlpe
model:
  head: spl
  spl:
    variant: sparse           # each joint reads its parent's prediction (nearest predicted ancestor)
    tree: kinematic
    hidden: 64                # Table 4's H3.6M setting
  simlpe:
    head_on: frames        # after the IDCT: one context vector a future frame (see models/simlpe.py)
