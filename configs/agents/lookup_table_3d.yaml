# Steering lookup table (agents/lookup_table.py): deadbeat_3d actions on a grid over
# (v, v*, |dtheta*|), mirror symmetry for dtheta* < 0. 10 x 10 x 11 nodes x 2 numbers = 2200,
# the budget of the 3-20-50-20-2 network of inverse_net_3d (2192).
n_speed: 10
n_target: 10
n_heading: 11
interpolation: trilinear  # or: nearest
