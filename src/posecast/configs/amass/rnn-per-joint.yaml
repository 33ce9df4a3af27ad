# RNN-per-joint (Table 7): plain output layer trained with the joint-wise loss.
base: amass/rnn
train:
  loss: joint_wise
