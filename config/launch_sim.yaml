launch_sim:
  ros__parameters:
    imu:
      # IMU error model (auv_attitude/core/imu_model.py, docs/IMU_MODEL.md).
      # Datasheet units; converted to SI once in code.
      accel_bias: 0.1             # mg, 1-sigma per axis (spec_is), paper Table 1
      accel_scale_factor: 300.0   # ppm, paper Table 1
      accel_misalignment: 10.0    # mrad, each off-diagonal term, paper Table 1
      accel_noise: 1.0            # mg per sample (mg/sqrt(Hz) if noise_is=density), paper Table 1
      gyro_bias: 80.0             # deg/h, 1-sigma per axis (spec_is), paper Table 1
      gyro_scale_factor: 5000.0   # ppm, paper Table 1
      gyro_misalignment: 1.0      # deg, each off-diagonal term, paper Table 1
      gyro_noise: 0.25            # deg/s per sample (deg/s/sqrt(Hz) if density), paper Table 1
      spec_is: sigma              # 'sigma' (1-sigma normal) or 'max' (uniform +-value); design
      noise_is: per_sample        # 'per_sample' or 'density' (sigma=density*sqrt(rate/2)); design
      r_imu: [0.0, 0.0, 0.05]     # m, IMU from body origin, FRD; assumed (research notes sec. 3)
      g: 9.80665                  # m/s^2, value of 1 g for mg/g conversions; standard gravity
      clip_to_range: true         # bool, saturate at full scale; typical MEMS IMU
      gyro_range: 2000.0          # deg/s, +-full scale per axis; typical MEMS IMU
      accel_range: 16.0           # g, +-full scale per axis; typical MEMS IMU
