# HumanMAC predicting the clean coefficients x̂₀: h36m-pos/humanmac with target x0 and the linear head (the baseline of
# h36m-pos/humanmac-spl: the target and the SPL compared apart).
base: h36m-pos/humanmac
model:
  humanmac:
    target: x0
