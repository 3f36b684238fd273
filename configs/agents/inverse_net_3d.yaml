# Mirror-symmetric inverse network of the spatial map (agents/inverse_net.py):
# (v, v*, |dtheta*|) -> (alpha, psi / dtheta*), 3-20-50-20-2 = 2192 numbers.
hidden: [20, 50, 20]
learning_rate: 3.0e-3
batch_size: 1024
max_epochs: 80        # a fixed epoch count keeps training reproducible
patience: 20
lr_patience: 4
lr_factor: 0.5
min_lr: 1.0e-5
val_fraction: 0.1
max_train_seconds: 600.0
torch_threads: 1
seed: 0
n_samples: 300000
chunk: 65536
