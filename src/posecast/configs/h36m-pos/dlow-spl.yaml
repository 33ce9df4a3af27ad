# DLow-SPL stage 2 on Human3.6M positions: h36m-pos/dlow on the VAE of h36m-pos/dlow-vae-spl (train.init_from=RUN).
base: h36m-pos/dlow
model:
  head: spl                     # in place of d_out: joint j from [d_mlp features, its parent's values] (docs/models/dlow.md)
  spl:
    variant: sparse
    tree: kinematic
    hidden: 64
