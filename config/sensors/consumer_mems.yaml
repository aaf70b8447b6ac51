# Sensor profile: a consumer MEMS IMU, uncalibrated beyond its factory trim (the class of BROAD's
# myon aktos-t).  Add it to a node's parameters as a second file:
#   --params-file config/attitude_estimator.yaml --params-file config/sensors/consumer_mems.yaml
# or in Python: dataclasses.replace(params, **estimators.load_profile(path)).
# Units and conventions: docs/SENSORS.md (a noise density here is the angle / velocity random
# walk: a sample over dt has sigma = density / sqrt(dt); a datasheet's one-sided density is
# sqrt(2) times it).
/**:
  ros__parameters:
    # 0.1 deg/s per sample at 285.7 Hz (BROAD, README of the data set: measured at rest):
    # 0.1 * pi / 180 / sqrt(285.7)
    sensor_gyro_noise_density: 1.03e-4   # rad/s/sqrt(Hz)
    # consumer MEMS gyros: in-run bias stability of the order of 10 deg/h
    sensor_gyro_bias_instability: 4.8e-5  # rad/s (10 deg/h)
    sensor_gyro_bias_time: 100.0         # s, its correlation time (the Allan minimum's)
    # BROAD: 0.33-0.59 deg/s at rest on the seven trials; 0.5 deg/s per axis
    sensor_gyro_turn_on_bias: 0.0087     # rad/s
    # consumer MEMS gyro datasheets: sensitivity tolerance of about 1 %
    sensor_gyro_scale_factor: 0.01       # ''
    # the unit's constant cross-axis terms are not calibrated (not described: not estimated)
    sensor_gyro_misalignment: 0.0        # rad
    # consumer MEMS gyro datasheets: cross-axis sensitivity of about 1 %, left as a rate error
    sensor_gyro_rate_error: 0.01         # ''
    # consumer MEMS accelerometers: 150-300 ug/sqrt(Hz) one-sided; 200 ug/sqrt(Hz) / sqrt(2)
    sensor_accel_noise_density: 1.4e-3   # m/s^2/sqrt(Hz)
    # the accelerometer's turn-on bias and misalignment of the unit: not described
    sensor_accel_bias: 0.0               # m/s^2
    sensor_accel_misalignment: 0.0       # rad
