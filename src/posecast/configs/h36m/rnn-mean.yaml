# RNN-mean (Table 6): plain output layer trained with the mean squared error (the RNN baseline).
base: h36m/rnn
