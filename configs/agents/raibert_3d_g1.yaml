# Raibert's foot placement in both horizontal directions (agents/raibert.py) for the G1 steering
# set (configs/slip/g1_steer.yaml, which names this file for raibert_3d).
gain: 0.15           # s, forward speed correction; best p95 speed error of 0, 0.02, 0.05, 0.08,
                     # 0.1, 0.15, 0.2, 0.3 on 5000 tuning targets (0.05, the human runner's: 24.7 %)
lateral_gain: null   # s; null: calibrated so the linearised turn is exact at the middle speed
stance_time: null    # s; null: measured from the steady stride at the middle speed
