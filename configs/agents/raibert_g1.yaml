# G1 templates (configs/slip/g1_v1.yaml for HumanoidRun-v1, g1.yaml for v0): train with
# --params g1_v1 (or g1); bounds come from that set.
# Raibert heuristic (agents/raibert.py): x_f = v T_s / 2 + gain (v - v*), angle = acos(x_f / l0).
gain: 0.05         # s; best p95 of 0, 0.02, 0.05, 0.08, 0.1, 0.15, 0.2 on 5000 tuning pairs
stance_time: null  # s; null: the stance time of the steady stride at mid-range speed
