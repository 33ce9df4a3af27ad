# HumanMAC-SPL on one CPU core: humaneva/humanmac-x0-cpu with the SPL in place of the output projection, per DCT token
# (joint j's coefficients from the token's context and its parent's; docs/models/humanmac.md). ~0.26 CPU s a step.
base: humaneva/humanmac-x0-cpu
model:
  head: spl
  spl:
    variant: sparse
    tree: kinematic
    hidden: 64
