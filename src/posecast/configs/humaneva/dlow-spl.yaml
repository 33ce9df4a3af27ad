# DLow-SPL stage 2 on HumanEva-I: humaneva/dlow on the VAE of humaneva/dlow-vae-spl (train.init_from=RUN); the SPL decodes.
base: humaneva/dlow
model:
  head: spl                     # in place of d_out: joint j from [d_mlp features, its parent's values] (docs/models/dlow.md)
  spl:
    variant: sparse
    tree: kinematic
    hidden: 64
