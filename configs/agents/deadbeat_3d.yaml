# Steering deadbeat (agents/deadbeat.py): Newton on the 2 x 2 system v' = v*, dtheta = dtheta*
# from the decoupled guess, with a bounded grid fallback. Bounds default to the SLIP set's
# (configs/slip/<params>.yaml: angles, speeds, azimuth_max_deg, heading_max_deg).
tol: 1.0e-11           # m/s and rad, on both residuals
max_newton: 30
n_scan: 24             # planar scan angles; side of the fallback grid
