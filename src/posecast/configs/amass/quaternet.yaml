# QuaterNet (Pavllo et al.) on AMASS (Table 5): hidden output layer 960 before the quaternion product.
base: amass/quaternet-spl
model:
  head: dense
  dense:
    hidden: 960
