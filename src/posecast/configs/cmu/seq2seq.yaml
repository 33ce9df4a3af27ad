# Seq2seq (Martinez et al.) on CMU-Mocap, Li et al.'s Euler protocol.
base: h36m/seq2seq
data:
  dataset: cmu
eval:
  protocol: cmu-euler-8
