# Parameters of the attitude estimator (auv_attitude/core/estimation/estimators.py, EstimatorParams).
# Flat names: load with auv_attitude.core.estimation.estimators.load_estimator_params(flat).
# Frames: body FRD, world NED, Euler ZYX (the paper's roll, pitch nose-up, yaw).
# Defaults here are the node's: the dataclass defaults, but init_mode (accel_window here,
# launcher in the core; auv_attitude/ros/node_params.py ESTIMATOR_NODE_DEFAULTS), which
# test_config_files.py and test_estimators.py check.  A simulated launch (auv-attitude run,
# montecarlo, sweep, the sim_graph launch files, replay of a launch bag) sets init_mode:
# launcher over this file: the tube attitude is known at power-on.
# Keyed /**: it applies to the node in any namespace (a key attitude_estimator: would apply
# only to a node of that name at the root, and be ignored in /weighted or /nav).
/**:
  ros__parameters:
    method: weighted              # '', accel | gyro | complementary | weighted | improved
    gravity: 9.80665              # m/s^2, norm-test reference; standard gravity
    gyro_integration: quaternion  # '', quaternion (exact exp map) | euler (eq. 6, forward Euler)
    rate_interpolation: hold      # '', hold (the current sample over the interval ending at
                                  # it: a gyro that averages over its interval, as MEMS gyros
                                  # and launch_sim's do) | trapezoid (mean of the last two:
                                  # point samples)
    # Initial attitude.  launcher: the tube attitude at IMU power-on (launch_sim scenario
    # tube_*_deg); accel_window: first stable accelerometer window (yaw from start_yaw), the
    # node's default: a robot is rarely level at power-on (imu_tools starts so too).
    init_mode: accel_window       # '', launcher | accel_window
    init_roll_deg: 0.0            # deg, launcher roll; launch_sim scenario.tube_roll_deg
    init_pitch_deg: 0.0           # deg, launcher pitch (nose up +); scenario.tube_pitch_deg
    init_yaw_deg: 0.0             # deg, launcher yaw; scenario.tube_yaw_deg
    init_window: 0.5              # s, accel_window: stable time before the first estimate
    init_norm_threshold: 0.01     # '', accel_window: max |norm(low-passed f) - g| / g; design
    init_rate_threshold: 0.05     # rad/s, accel_window: max norm(low-passed omega); design
    # Complementary filter, eq. 7 (no gating).  Least-squares output-error fit:
    #   auv_attitude.core.analysis.tuning.design_complementary_gains(
    #       LaunchConfig.from_flat(load_parameter_file('config/launch_sim.yaml', 'launch_sim')),
    #       runs_train=100, runs_val=500, seed=100, rate_hz=100.0)
    #   (training seed 100, validation seed 101, window 0-20 s, zeta >= 0.5, other
    #   parameters at these defaults)
    #   -> Kp 0.009760 rad/s, Ki 2.862e-07 rad^2/s^2 (zeta 9.12, omega_n 5.3e-4 rad/s);
    #   RMS roll/pitch train 0.299/0.431 deg, validation (500 runs) 0.281/0.428 deg.
    #   With these launch accelerations the best ungated eq. 7 barely uses the accelerometer.
    #   (Fitted on point-sampled gyro data with trapezoid integration; with the interval-mean
    #   gyro and hold of today the 500-run per-sample Monte Carlo, seed 1, gives 0.277/0.428.)
    cf_kp: 0.009760173238033992 # rad/s, Kp of eq. 7; LS fit above
    cf_ki: 2.861771520162061e-07 # rad^2/s^2, Ki of eq. 7; LS fit above
    # Weighted fusion, eq. 8 (paper sec. 6): W_accel = sigmoid(norm test) * linear(rate test).
    weighted_norm_threshold: 0.003  # '', |norm(f) - g| / g where the sigmoid is 1/2; paper 0.3 %
    weighted_norm_width: 0.0005   # '', sigmoid width (1/slope); design, the paper gives none
    weighted_norm_tau: 0.0        # s, low-pass of the norm error (0 = raw, as the paper)
    weighted_rate_threshold: 0.1  # rad/s, norm(omega) where the rate weight reaches 0; paper
    weighted_gyro: fused          # '', fused: from the fused estimate | independent: eq. 8 literally
    maneuver_gyro_below: 0.1      # '', accel weight below which a sample is 'high maneuver'
    maneuver_accel_above: 0.9     # '', accel weight above which a sample is 'stable'
    # The launcher attitude's uncertainty (improved's start, the orientation covariance).
    init_attitude_sigma: 0.0035   # rad, 1-sigma launcher attitude; design (0.2 deg)
    # The sensor, in physical units (docs/SENSORS.md).  These defaults are the `default`
    # profile, safe from consumer MEMS to FOG grade; a sensor profile of config/sensors/
    # (a second --params-file) describes a sensor better.
    sensor_gyro_noise_density: 2.6e-4  # rad/s/sqrt(Hz), angle random walk; 0.015 deg/s/sqrt(Hz)
    sensor_gyro_bias_instability: 1.5e-4  # rad/s, bias instability (Allan floor); 30 deg/h
    sensor_gyro_bias_time: 100.0  # s, correlation time of the bias instability
    sensor_gyro_turn_on_bias: 0.035  # rad/s, 1-sigma bias at power-on; 2 deg/s
    sensor_gyro_scale_factor: 0.01  # '', 1-sigma scale-factor error; 1 %
    sensor_gyro_misalignment: 0.0  # rad, 1-sigma of each constant cross-axis term; 0 = not described
    sensor_gyro_rate_error: 0.01  # '', rate-proportional error left (nonlinearity, ...); 1 %
    sensor_accel_noise_density: 2.0e-3  # m/s^2/sqrt(Hz), velocity random walk; 200 ug/sqrt(Hz)
    sensor_accel_bias: 0.0        # m/s^2, 1-sigma accelerometer turn-on bias; 0 = not described
    sensor_accel_misalignment: 0.0  # rad, 1-sigma accelerometer misalignment; 0 = not described
    gyro_bias_limit: 0.035        # rad/s, largest bias (rest detector, improved's clip); VQF's 2 deg/s
    # Heading from the magnetometer (imu/mag; core/estimation/heading.py, docs/HEADING.md):
    # every method's yaw corrected by the horizontal field, never its tilt.
    use_mag: false                # '', subscribe imu/mag and correct the heading (imu_tools' name)
    mag_declination_deg: 0.0      # deg, east positive, added for true north; 0 = magnetic north
    sensor_mag_noise: 1.0e-6      # T, 1-sigma white noise of one magnetometer sample per axis
    sensor_mag_rate: 100.0        # Hz, the magnetometer's own output rate
    sensor_mag_delay: 0.01        # s, age of a magnetometer sample against its gyro sample
    mag_field_error: 0.01         # '', 1-sigma error of a calibrated field, fraction of its norm
    mag_error_time: 10.0          # s, correlation time of that error
    mag_reference_norm: 0.0       # T, the undisturbed field's intensity; 0 = learn it (and the dip)
    mag_reference_dip_deg: 0.0    # deg, its inclination, down positive (read when the norm > 0)
    mag_norm_tolerance: 0.1       # '', a norm this fraction off the reference is disturbed; VQF
    mag_dip_tolerance_deg: 10.0   # deg, a dip this far off the reference is disturbed; VQF
    mag_reference_time: 5.0       # s, steady field that becomes the reference (x4 to replace one)
    mag_innovation_gate: 5.0      # sigma, heading innovation beyond which the field is disturbed
    mag_reacquire_time: 20.0      # s, gate-only rejection after which the field is taken again
    # Improved: a tilt error-state Kalman filter that measures gravity through the velocity
    # (core/estimation/methods/improved.py); its priors come from the sensor_* figures, these
    # are the motion of the platform (docs/SENSORS.md).
    improved_start_tilt_sigma: 0.1  # rad, accel_window: 1-sigma tilt of the first estimate
    improved_velocity_floor: 0.02  # m/s, smallest velocity fluctuation at apparent rest
    improved_velocity_time: 1.0   # s, correlation time of the velocity fluctuation
    improved_motion_release: 1.0  # s, release of the peak-held fluctuation
    improved_launch_velocity: 0.2  # m/s, launcher: fluctuation above which the velocity is restarted
    improved_slow_turn_rate: 0.001745  # rad/s, undetected turn about gravity at rest; 0.1 deg/s
    improved_slow_turn_time: 10.0  # s, its correlation time
    improved_rate_error_angle: 1.0  # rad, angle turned over which sensor_gyro_rate_error adds up
    improved_innovation_gate: 5.0  # sigma, velocity innovation beyond which the velocity restarts
    improved_kf_period: 0.1       # s, covariance prediction and measurement interval
    # Rest detector (init_mode accel_window, and improved's bias at rest); VQF's defaults.
    rest_tau: 0.5                 # s, low-pass of gyro and accelerometer
    rest_min_time: 1.5            # s, within the thresholds before rest is declared
    rest_gyro_threshold: 0.035    # rad/s, max gyro deviation from its low-pass (2 deg/s)
    rest_accel_threshold: 0.5     # m/s^2, max accelerometer deviation from its low-pass
    # The orientation covariance of the methods without a Kalman filter (attitude_covariance).
    covariance_disturbance_time: 1.0  # s, correlation time of sustained acceleration
    covariance_lever_arm: 0.1     # m, distance to the rotation centre (centripetal term)
    # Frames and outputs under imu_tools' names (auv_attitude/ros/node_params.py, FrameParams;
    # the README's robot-stack section compares them with imu_tools').
    world_frame: enu              # '', world frame of the published orientation: enu | ned | nwu
    fixed_frame: odom             # '', parent frame of /tf, frame_id of attitude/pose; a tf2 frame id
    base_frame: ''                # '', body frame of the outputs with mount_rpy_deg; '' = the input's
                                  # frame_id (not the /tf child: that is the IMU's frame)
    publish_tf: true              # '', /tf fixed_frame -> the input's frame_id (needs tf2_msgs)
    reverse_tf: false             # '', /tf the other way: the input's frame_id -> fixed_frame
    constant_dt: 0.0              # s, integrate each sample over this instead of the stamps; 0 = stamps
    orientation_stddev: 0.0       # rad, fixed reported stddev per axis; 0 = from the estimator's state
    publish_corrected_rate: true  # '', imu/data angular_velocity less the estimated gyro bias
                                  # (improved; the other methods estimate none: the raw rate)
    mount_rpy_deg: [0.0, 0.0, 0.0]  # deg, IMU frame in the body frame (needs base_frame)
    start_yaw: auto               # '', zero (yaw 0 in world_frame, as imu_tools) | init_yaw_deg
                                  # (that heading from north) | auto (launcher: init_yaw_deg,
                                  # accel_window: zero)
    # imu_tools' switches that ask for what this node does (ros/node_params.py ImuToolsParams):
    # declared, accepted at these values only; another is refused at start with the reason.
    # do_bias_estimation is declared too, as the method does (true for improved): not here.
    # The gains (gain, zeta, gain_acc, gain_mag, bias_alpha, do_adaptive_gain) are refused.
    stateless: false              # '', every method keeps a state
    remove_gravity_vector: false  # '', imu/data keeps the specific force
    publish_debug_topics: false   # '', no imu/rpy/*: attitude/rpy and attitude/weights instead
    yaw_offset: 0.0               # rad, use start_yaw and init_yaw_deg
    declination: 0.0              # rad, use mag_declination_deg
    # QoS: rclpy's qos_overrides.<topic>.<publisher|subscription>.<history|depth|reliability>,
    # e.g. qos_overrides./imu/data_raw.subscription.reliability: reliable (the defaults come
    # from node.reliability, node.depth below; auv_attitude/ros/qos.py).
    # Node (auv_attitude/nodes/attitude_estimator.py, NodeParams)
    node:
      reliability: best_effort    # QoS of the imu/data_raw subscription: best_effort | reliable
      depth: 100                  # messages, subscription depth: 1 s at 100 Hz of history for a
                                  # held-up node (rclpy's sensor-data QoS uses 5, which a loaded
                                  # machine's 50 ms pause overflows at 100 Hz: samples lost)
      diagnostics_period: 1.0     # s, period of /diagnostics
      # Input checks of /diagnostics, as diagnostic_updater's FrequencyStatus, TimeStampStatus
      rate_tolerance: 0.1         # '', WARN outside expected_rate * (1 +- this); 0 = no rate check
      min_stamp_delay: -1.0       # s, ERROR for a stamp more than this far in the future
      max_stamp_delay: 0.5        # s, ERROR for a sample this late on the node clock; 0 = no check
      # wait_for: ['imu/data=2']  # subscribe to the input once these outputs are matched
      #                           # ('<topic>=<n>'; default none, empty lists cannot be written)
      wait_timeout: 30.0          # s, subscribe anyway after waiting this long
      max_batch: 100              # messages, most queued inputs handled per executor wake-up
      # low_latency: each input handled when it arrives; low_cpu: a thread wakes every
      # node.period and handles what is queued as CDR bytes (same outputs, less CPU, half a
      # period more latency on average; node.depth must hold one period of input)
      input_mode: low_latency     # '', low_latency | low_cpu
      period: 0.002               # s, low_cpu wake-up period
    # Input checks (auv_attitude/core/estimation/input_guard.py, GuardParams)
    input:
      max_gap: 0.5                # s, a longer stamp gap is bridged or resets (see gap_tilt_tolerance)
      reset_jump: 1.0             # s, a larger backwards jump is a restart (launcher attitude)
      min_accel_norm: 0.1         # m/s^2, smaller specific-force norms are a dead sensor
      # Samples missing from the stamps (dropped input): an interval longer than 1.5 periods
      # counts round(interval / period) - 1 under 'missing' (diagnostics, closing report).
      expected_rate: 0.0          # Hz, IMU sample rate; 0 = learned from the first 20 intervals
      # After a gap: at rest, and the accelerometer tilt within this of the estimate -> the
      # estimate goes on (bridged, stays valid); else re-initialise from a stable accel window.
      gap_tilt_tolerance: 3.0     # deg, 0 = always re-initialise; design
    # Sensor full scale (auv_attitude/core/estimation/input_guard.py, SensorRange): a sample with an axis
    # beyond it is no reading (skipped, counted as gyro_over_range / accel_over_range).
    # Datasheet units, as launch_sim's imu.gyro_range / imu.accel_range.
    imu:
      gyro_range: 2000.0          # deg/s, +-full scale per axis; typical MEMS
      accel_range: 16.0           # g, +-full scale per axis; typical MEMS
    # The magnetometer input on imu/mag, with use_mag (auv_attitude/core/estimation/mag_input.py,
    # MagInputParams): field = mag_soft_iron @ (reading - mag_bias), then paired by stamp.
    mag_bias_x: 0.0               # T, hard-iron offset (imu_filter_madgwick's name)
    mag_bias_y: 0.0               # T
    mag_bias_z: 0.0               # T
    mag_soft_iron: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]  # '', row-major 3 x 3; singular refused
    mag_max_age: 0.05             # s, an IMU sample takes the newest unused sample at most this old
    mag_range: 0.0049             # T, +-full scale per axis (AK8963, AK09916); at or beyond: saturated
