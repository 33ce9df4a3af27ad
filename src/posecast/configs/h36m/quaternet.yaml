# QuaterNet (Pavllo et al.) on H3.6M: the original linear output before the quaternion product.
base: h36m/quaternet-spl
model:
  head: linear
