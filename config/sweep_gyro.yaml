# Sweep file of `auv-attitude sweep` (auv_attitude/apps/sweep_runner.py; docs/SWEEP.md): what gyro
# bias and gyro misalignment each estimator tolerates for 1 deg. Scales of Table 1's figures in
# config/launch_sim.yaml (80 deg/h and 1 deg); every other term at Table 1, random noise read as
# the launch_sim file says (per_run). 9 x 5 = 45 cells, each a 500-run Monte Carlo, seed 1.
# Use: auv-attitude sweep --sweep config/sweep_gyro.yaml --out runs/sweep-gyro
design: grid
axes:
  gyro_bias: [0.25, 0.5, 1, 2, 4, 8, 16, 32, 64]
  gyro_misalignment: [0.5, 1, 2, 4, 8]
runs: 500
seed: 1
threshold: 1.0
