# HumanMAC-SPL: h36m-pos/humanmac-x0 with the SPL in place of the output projection, per DCT token (docs/models/humanmac.md).
base: h36m-pos/humanmac-x0
model:
  head: spl
  spl:
    variant: sparse
    tree: kinematic
    hidden: 64
