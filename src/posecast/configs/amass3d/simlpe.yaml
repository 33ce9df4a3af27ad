# siMLPe on AMASS 3D joints (the amass-3d protocol; siMLPe's exps/baseline_amass): siMLPe's network on the
# 18 scored joints of smpl_p3d0 (54 channels), one roll-out of 25 frames; 3e-4 for 100,000 steps, then 1e-5, 115,000 in all.
base: h36m3d/simlpe
model:
  simlpe:
    out: 25                     # one roll-out of 25 (trained on 25)
data:
  dataset: amass-3d
  representation: xyz           # joints 4..21 in metres, root rotation zeroed (docs/protocols/mpjpe.md)
  target_frames: 25
  windows: per-sequence         # siMLPe's AMASS loader: one random window of 50 + 25 from each sequence
train:
  lr_milestones: [100000]       # update_lr_multistep: 1e-5 after step 100,000
  lr_values: [1.0e-5]
  max_steps: 115000             # cos_lr_total_iters
  checkpoint_every: 5000
eval:
  protocol: amass-3d
  validation_frames: 25
