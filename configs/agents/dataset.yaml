# Dataset generation (agents/dataset.py, `slip-gym generate-data`). Speeds in m/s.
# Speed and angle ranges default to the SLIP config's bounds; the kept next-apex speeds
# are those within 0.1 m/s of the speed range (the targets ever asked for).
n_valid: 1000000
seed: 0
branch_step: 1.0e-5  # rad; a sample is on the increasing branch when f(v, a + step) > f(v, a)
chunk: 65536
workers: 2
