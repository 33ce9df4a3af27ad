# DLow-SPL stage 1 on HumanEva-I: humaneva/dlow-vae with the SPL in place of the decoder's output layer. Then humaneva/dlow-spl.
base: humaneva/dlow-vae
model:
  head: spl                     # in place of d_out: joint j from [d_mlp features, its parent's values] (docs/models/dlow.md)
  spl:
    variant: sparse
    tree: kinematic
    hidden: 64
