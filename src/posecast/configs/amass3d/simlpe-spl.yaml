# siMLPe-SPL on AMASS 3D joints: amass3d/simlpe with fc_out replaced by a sparse SPL over the 18 joints' tree.
base: amass3d/simlpe
model:
  head: spl
  spl:
    variant: sparse
    tree: kinematic
    hidden: 64
  simlpe:
    head_on: frames
