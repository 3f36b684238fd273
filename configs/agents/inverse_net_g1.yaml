# G1 templates (configs/slip/g1_v1.yaml for HumanoidRun-v1, g1.yaml for v0): train with
# --params g1_v1 (or g1); bounds come from that set.
# Supervised inverse-map network (agents/inverse_net.py), the paper's 2-20-50-20-1 MLP.
hidden: [20, 50, 20]
dropout: 0.0           # drop probability after each hidden ReLU (training only)
learning_rate: 3.0e-3  # Adam
batch_size: 1024
max_epochs: 150       # the budget: a fixed epoch count keeps the weights independent of the load
patience: 20           # epochs without validation improvement before stopping
lr_patience: 4         # ReduceLROnPlateau
lr_factor: 0.5
min_lr: 1.0e-5
val_fraction: 0.1
max_train_seconds: 600.0  # safety cap only
torch_threads: 1          # one thread trains this small net faster than two
seed: 0
dataset:                 # agents/dataset.py DatasetConfig overrides
  n_valid: 200000
  workers: 2
