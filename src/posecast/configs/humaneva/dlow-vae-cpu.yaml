# DLow stage 1 on one CPU core: humaneva/dlow-vae unchanged (7,500 steps of batch 64, ~0.17–0.21 CPU s a step: ~25 min).
# Then humaneva/dlow-cpu. Run with OMP_NUM_THREADS=1.
base: humaneva/dlow-vae
