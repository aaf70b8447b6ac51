# Sensor profile: a tactical or navigation grade FOG IMU (the class of an AUV's INS, logged raw:
# rates include the earth's rotation).  Add it as a second --params-file; units: docs/SENSORS.md.
/**:
  ros__parameters:
    # FOG angle random walk 0.01 deg/sqrt(h); also the quantisation of a log at 1e-4 rad/s and
    # 100 Hz (1e-4 / sqrt(12) * sqrt(0.01))
    sensor_gyro_noise_density: 2.9e-6    # rad/s/sqrt(Hz)
    # the earth's rotation, 15.04 deg/h, is a bias to a filter that does not model it, and it
    # turns in the body axes with the heading: that, not the FOG's own < 0.05 deg/h, wanders
    sensor_gyro_bias_instability: 7.3e-5  # rad/s
    sensor_gyro_bias_time: 60.0          # s, a turn of the vehicle
    # the earth rate and a tactical FOG's 1 deg/h
    sensor_gyro_turn_on_bias: 1.0e-4     # rad/s
    # FOG scale factor 100 ppm
    sensor_gyro_scale_factor: 1.0e-4     # ''
    # a factory-calibrated unit's residual cross-axis, 0.1 mrad: left as a rate error
    sensor_gyro_misalignment: 0.0        # rad
    sensor_gyro_rate_error: 1.0e-4       # ''
    # tactical accelerometers: 50 ug/sqrt(Hz) one-sided; / sqrt(2)
    sensor_accel_noise_density: 3.5e-4   # m/s^2/sqrt(Hz)
    # the accelerometer's turn-on bias and misalignment of the unit: not described
    sensor_accel_bias: 0.0               # m/s^2
    sensor_accel_misalignment: 0.0       # rad
