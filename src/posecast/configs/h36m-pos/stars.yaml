# STARS on Human3.6M positions (docs/models/stars.md): the released network of `posecast import stars h36m_0500.p`;
# 20 DCT coefficients of 25 + 100 frames, 16 joints, 5 × 10 anchor pairs = 50 futures; 409,884 parameters.
# posecast does not train STARS (its objective is not implemented): this preset describes the imported run.
model:
  backbone: stars
  stars:
    dct_n: 20
    t_his: 25
    t_pred: 100
data:
  dataset: h36m-positions
  representation: xyz           # root-relative joint positions in metres, the root dropped
  normalization: none
  seed_frames: 25
  target_frames: 100
eval:
  protocol: h36m-dlow
