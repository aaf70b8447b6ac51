# Sensor profile: the paper's Table 1 IMU (Hyun et al. 2024), its random noise read once per run
# (a constant offset: a turn-on bias; launch_sim's default reading): what
# auv_attitude.core.analysis.montecarlo.sensor_figures gives for config/launch_sim.yaml
# (test_sensor_profiles checks it).  Add it as a second --params-file; units: docs/SENSORS.md.
/**:
  ros__parameters:
    # no white noise: Table 1's random noise is an offset per run
    sensor_gyro_noise_density: 0.0       # rad/s/sqrt(Hz)
    # Table 1 has no bias instability
    sensor_gyro_bias_instability: 0.0    # rad/s
    sensor_gyro_bias_time: 100.0         # s (unused without an instability)
    # Table 1 gyro bias 80 deg/h and random noise 0.25 deg/s, root-sum-squared
    sensor_gyro_turn_on_bias: 4.381e-3   # rad/s
    # Table 1 gyro scale factor 5000 ppm
    sensor_gyro_scale_factor: 0.005      # ''
    # Table 1 gyro misalignment 1 deg, each of the six terms (estimated)
    sensor_gyro_misalignment: 0.01745    # rad
    # nothing else: the simulated gyro error is its scale factor and misalignment
    sensor_gyro_rate_error: 0.0          # ''
    # no white noise: the accelerometer's random noise is an offset per run too
    sensor_accel_noise_density: 0.0      # m/s^2/sqrt(Hz)
    # Table 1 accelerometer bias 0.1 mg and random noise 1 mg, root-sum-squared
    sensor_accel_bias: 9.856e-3          # m/s^2
    # Table 1 accelerometer misalignment 10 mrad (estimated); its 300 ppm scale factor is left
    # out (a tilt error below 0.02 deg)
    sensor_accel_misalignment: 0.01      # rad
