# DLow-SPL stage 1 on Human3.6M positions: h36m-pos/dlow-vae with the SPL in place of the decoder's output layer. Then h36m-pos/dlow-spl.
base: h36m-pos/dlow-vae
model:
  head: spl                     # in place of d_out: joint j from [d_mlp features, its parent's values] (docs/models/dlow.md)
  spl:
    variant: sparse
    tree: kinematic
    hidden: 64
