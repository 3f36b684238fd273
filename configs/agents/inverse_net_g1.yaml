# G1 template (configs/slip/g1.yaml): train with --params g1; bounds come from that set.
# Supervised inverse-map network (agents/inverse_net.py), the paper's 2-20-50-20-1 MLP.
hidden: [20, 50, 20]
dropout: 0.0           # drop probability after each hidden ReLU (training only)
learning_rate: 3.0e-3  # Adam
batch_size: 1024
# The budget is a fixed epoch count, so the weights do not depend on the machine's load.
# Measured 2026-12-13 on the 2-core shared dev machine (taskset -c 1, Python 3.11):
#   slip-gym train inverse_net --params g1 --config configs/agents/inverse_net_g1.yaml --out DIR
#   150 epochs in 58 s (65 s with the 200 k-sample dataset), held-out template error
#   (2 000 pairs) median 0.019 %, p95 0.064 %, max 0.199 %; two trainings gave
#   byte-identical weights.npz and model.pt. 400 epochs: 159 s, median 0.018 %, p95
#   0.057 % (validation MSE 14 % lower for 2.7x the time).
max_epochs: 150
patience: 20           # epochs without validation improvement before stopping
lr_patience: 4         # ReduceLROnPlateau
lr_factor: 0.5
min_lr: 1.0e-5
val_fraction: 0.1
max_train_seconds: 600.0 # safety cap only; a wall-clock budget would make the weights depend on the machine's load
torch_threads: 1          # as for the human runner: one thread trains this small net faster than two
seed: 0
dataset:                 # agents/dataset.py DatasetConfig overrides
  n_valid: 200000
  workers: 2
