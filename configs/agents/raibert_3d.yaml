# Raibert's foot placement in both horizontal directions (agents/raibert.py).
gain: 0.05           # s, forward speed correction
lateral_gain: null   # s; null: calibrated so the linearised turn is exact at the middle speed
stance_time: null    # s; null: measured from the steady stride at the middle speed
