# HumanMAC on one CPU core: humaneva/humanmac at width 256, FFN 512 (8 heads, 4 blocks, 10 coefficients, 1,000 diffusion
# steps), 8,000 steps of batch 64 (~0.21–0.27 CPU s a step: ~30–36 min), ×0.9 at the authors' milestones scaled to
# the schedule, sampled with 25 DDIM steps (K = 50 for the 188 test windows: ~4–5 min). Run with OMP_NUM_THREADS=1.
base: humaneva/humanmac
model:
  humanmac:
    width: 256
    ffn: 512
    ddim_steps: 25              # levels 961, 921, …, 1 → 0 (the authors' 100 for the GPU recipe)
train:
  max_steps: 8000
  lr_milestones: [1200, 2400, 3600, 4400, 5600, 7200]  # epochs 75 … 450 of 501, as fractions of 8,000 steps
  validate_every: 2000
  checkpoint_every: 1000
  log_every: 100
