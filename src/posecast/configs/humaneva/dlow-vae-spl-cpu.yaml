# DLow-SPL stage 1 on one CPU core: humaneva/dlow-vae-cpu with the SPL head (~0.40 CPU s a step: ~50 min). Then humaneva/dlow-spl-cpu.
base: humaneva/dlow-vae-cpu
model:
  head: spl                     # in place of d_out: joint j from [d_mlp features, its parent's values] (docs/models/dlow.md)
  spl:
    variant: sparse
    tree: kinematic
    hidden: 64
