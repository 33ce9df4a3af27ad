# STARS on HumanEva-I (docs/models/stars.md): the released network of `posecast import stars humaneva_0500.p`;
# 8 DCT coefficients of 15 + 60 frames, 14 joints, 5 × 10 anchor pairs = 50 futures; 303,100 parameters.
# posecast does not train STARS (its objective is not implemented): this preset describes the imported run.
model:
  backbone: stars
  stars:
    dct_n: 8
    t_his: 15
    t_pred: 60
data:
  dataset: humaneva
  representation: xyz           # root-relative joint positions in metres, the root dropped
  normalization: none
  seed_frames: 15
  target_frames: 60
eval:
  protocol: humaneva-dlow
