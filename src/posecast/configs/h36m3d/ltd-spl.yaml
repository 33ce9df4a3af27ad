# ltd-SPL on H3.6M 3D joints: h36m3d/ltd with gc7 replaced by a sparse SPL along the kinematic tree (models/gcn.py).
base: h36m3d/ltd
model:
  head: spl
  spl:
    variant: sparse           # each joint reads its own 3 nodes' features and its parent's predicted output
    tree: kinematic
    hidden: 64                # Table 4's H3.6M setting
