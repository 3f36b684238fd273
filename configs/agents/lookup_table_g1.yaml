# G1 templates (configs/slip/g1_v1.yaml for HumanoidRun-v1, g1.yaml for v0): train with
# --params g1_v1 (or g1); bounds come from that set.
# Lookup table (agents/lookup_table.py): deadbeat angles on a grid over (v_n, v*_n+1).
# 46 x 46 = 2116 stored numbers, the budget of the paper's 2-20-50-20-1 network (2151).
n_speed: 46
n_target: 46
interpolation: bilinear  # or: nearest
