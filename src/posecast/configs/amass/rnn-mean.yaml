# RNN-mean (Table 7): plain output layer trained with the mean squared error (the RNN baseline).
base: amass/rnn
