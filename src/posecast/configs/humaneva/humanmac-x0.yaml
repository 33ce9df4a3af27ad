# HumanMAC predicting the clean coefficients x̂₀: humaneva/humanmac with target x0 and the linear head (the baseline of
# humaneva/humanmac-spl: the target and the SPL compared apart).
base: humaneva/humanmac
model:
  humanmac:
    target: x0
