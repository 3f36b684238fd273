# Steering lookup table (agents/lookup_table.py) for the G1 steering set (configs/slip/g1_steer.yaml,
# which names this file for lookup_table_3d): deadbeat_3d actions on a grid over (v, v*, |dtheta*|).
# The budget of lookup_table_3d.yaml (2 x 15 x 15 x 5 = 2250 numbers, inverse_net_3d: 2192)
# spent on the speeds: the set's turns span 12 deg, so 5 heading nodes keep the human table's
# 3 deg spacing, and the speed nodes lie 0.057 m/s apart (10 nodes: 0.089), where the reachable
# speed changes of the G1 are a band of a few tenths of a m/s around v* = v.
n_speed: 15
n_target: 15
n_heading: 5
interpolation: trilinear  # or: nearest
