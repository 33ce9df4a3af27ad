# DLow-SPL stage 2 on one CPU core: humaneva/dlow-cpu with the SPL head (~0.65 CPU s a step: ~32 min); train.init_from=RUN of humaneva/dlow-vae-spl-cpu.
base: humaneva/dlow-cpu
model:
  head: spl                     # in place of d_out: joint j from [d_mlp features, its parent's values] (docs/models/dlow.md)
  spl:
    variant: sparse
    tree: kinematic
    hidden: 64
