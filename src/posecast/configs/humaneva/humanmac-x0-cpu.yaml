# HumanMAC predicting the clean coefficients x̂₀ on one CPU core: humaneva/humanmac-cpu with target x0 and the linear
# head — the baseline of humaneva/humanmac-spl-cpu, so that the target and the SPL are compared apart.
base: humaneva/humanmac-cpu
model:
  humanmac:
    target: x0
