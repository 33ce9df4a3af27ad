# RNN-per-joint (Table 6): plain output layer trained with the joint-wise loss.
base: h36m/rnn
train:
  loss: joint_wise
