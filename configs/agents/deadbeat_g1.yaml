# G1 templates (configs/slip/g1_v1.yaml for HumanoidRun-v1, g1.yaml for v0): train with
# --params g1_v1 (or g1); bounds come from that set.
# Deadbeat optimiser (agents/deadbeat.py): bounded root finding on the exact return map.
# Angle and speed bounds default to the SLIP config's (configs/slip/<params>.yaml).
n_scan: 24          # angles of the initial scan over [angle_min, angle_max]
speed_tol: 1.0e-10  # m/s, stop when |f(v, angle) - target| is below this
angle_tol: 1.0e-13  # rad, stop when the bracket is narrower than this
