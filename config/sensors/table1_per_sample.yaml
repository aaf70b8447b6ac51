# Sensor profile: the paper's Table 1 IMU (Hyun et al. 2024), its random noise read per sample
# (white), at launch_sim's 100 Hz: what auv_attitude.core.analysis.montecarlo.sensor_figures
# gives for config/launch_sim.yaml with imu.*_noise_reading per_sample (test_sensor_profiles
# checks it).  Add it as a second --params-file; units: docs/SENSORS.md.
/**:
  ros__parameters:
    # Table 1 gyro random noise 0.25 deg/s per sample at 100 Hz: 0.25 * pi / 180 * sqrt(0.01)
    sensor_gyro_noise_density: 4.363e-4  # rad/s/sqrt(Hz)
    # Table 1 has no bias instability (the simulated bias is constant over a run)
    sensor_gyro_bias_instability: 0.0    # rad/s
    sensor_gyro_bias_time: 100.0         # s (unused without an instability)
    # Table 1 gyro bias 80 deg/h
    sensor_gyro_turn_on_bias: 3.879e-4   # rad/s
    # Table 1 gyro scale factor 5000 ppm
    sensor_gyro_scale_factor: 0.005      # ''
    # Table 1 gyro misalignment 1 deg, each of the six terms (estimated)
    sensor_gyro_misalignment: 0.01745    # rad
    # nothing else: the simulated gyro error is its scale factor and misalignment
    sensor_gyro_rate_error: 0.0          # ''
    # Table 1 accelerometer random noise 1 mg per sample at 100 Hz: 9.80665e-3 * sqrt(0.01)
    sensor_accel_noise_density: 9.807e-4  # m/s^2/sqrt(Hz)
    # Table 1 accelerometer bias 0.1 mg
    sensor_accel_bias: 9.807e-4          # m/s^2
    # Table 1 accelerometer misalignment 10 mrad (estimated); its 300 ppm scale factor is left
    # out (a tilt error below 0.02 deg)
    sensor_accel_misalignment: 0.01      # rad
