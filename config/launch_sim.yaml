# Parameters of the launch_sim node (ROS 2 parameter file). Every parameter is here with its
# default (test/test_config_files.py checks them against the code), its unit and its source.
# Use: ros2 run auv_attitude launch_sim --ros-args --params-file config/launch_sim.yaml
launch_sim:
  ros__parameters:
    # Node (auv_attitude/nodes/launch_sim.py, LaunchSimParams)
    rate_hz: 100.0              # Hz, IMU sample rate (paper: 100 Hz); the dynamics step divides 1/rate
    real_time_factor: 1.0       # sim s per wall s; 0 = as fast as possible, lossless for subscribers
    seed: 0                     # seed of the sensor-error and dispersion draws
    sensor_errors: true         # apply the IMU error model (false: imu/data_raw = imu/data_true)
    disperse: false             # draw launch dispersions (scenario.*_sigma)
    frame_id: imu_link          # frame_id of the IMU messages (REP 145 default)
    world_frame_id: odom        # ENU world frame of ground_truth/pose (REP 105)
    wait_for_subscribers: 0     # wait for this many imu/data_raw subscribers before starting
    wait_timeout: 30.0          # s, start anyway after this long
    block_size: 100             # samples per acknowledged block when real_time_factor = 0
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
