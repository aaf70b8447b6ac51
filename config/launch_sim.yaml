# Parameters of the launch_sim node (ROS 2 parameter file). Every parameter is here with its
# default (test/test_config_files.py checks them against the code), its unit and its source.
# Use: ros2 run auv_attitude launch_sim --ros-args --params-file config/launch_sim.yaml
# Keyed /**: it applies to the node in any namespace (a key launch_sim: would apply
# only to a node of that name at the root, and be ignored in /weighted or /nav).
/**:
  ros__parameters:
    vehicle:
      # Vehicle: 2.5 m x 0.25 m decoy with the Fossen REMUS 100 structure.
      # auv_attitude/core/simulation/vehicle_params.py VehicleParams; SI units, Fossen signs.
      length: 2.5                      # m; assumed: scenario sizing
      diameter: 0.25                   # m; assumed: scenario sizing
      # mass: assumed near-neutral, rho*0.8*pi*D^2*L/4
      mass: 100.0                      # kg; source above
      buoyancy_ratio: 1.0              # -; assumed W = B (neutral)
      z_g: 0.01                        # m; assumed REMUS 0.02
      ixx: 0.78                        # kg m^2; assumed solid cylinder 0.5*m*r^2
      iyy: 42.0                        # kg m^2; assumed 0.8*m*(3r^2+L^2)/12
      izz: 42.0                        # kg m^2; assumed 0.8*m*(3r^2+L^2)/12
      x_udot: -2.1                     # kg; Lamb's k-factors (prolate spheroid) k1 = 0.0207 at L/D = 10
      y_vdot: -96.0                    # kg; Lamb's k-factors (prolate spheroid) k2 = 0.960
      m_qdot: -28.0                    # kg m^2; Lamb's k-factors (prolate spheroid) k' = 0.8835
      k_pdot: -0.23                    # kg m^2; Fossen remus100 (MSS toolbox) r44 = 0.3 * Ixx
      # munk_moment_scale: Fossen remus100 (MSS toolbox) zeroes the Munk moment
      munk_moment_scale: 0.0           # -; source above
      axial_drag_coefficient: 0.2      # -; Prestero REMUS (MIT thesis 2001) cdu = 0.2 (range 0.1-0.42)
      # hull_lift_slope: Fossen remus100 (MSS toolbox) CL_alpha = pi*AR/(1+sqrt(1+(AR/2)^2)),
      # AR = D^2/S
      hull_lift_slope: 0.224           # 1/rad; source above
      # crossflow_drag_coefficient: Fossen remus100 (MSS toolbox) Hoerner 2-D cylinder
      crossflow_drag_coefficient: 1.1  # -; source above
      crossflow_strips: 20             # -; Fossen remus100 (MSS toolbox)
      # roll_linear_damping: assumed bare hull, low so the unfinned roll passes 100
      # deg (paper Fig. 2); Fossen zeta = 0.3 would give -1.9
      roll_linear_damping: -0.5        # N m s; source above
      roll_quadratic_damping: -0.3     # N m s^2; assumed Prestero REMUS -0.13
      fin_area: 0.008                  # m^2; assumed
      fin_lift_slope: 3.0              # 1/rad; after Prestero REMUS (MIT thesis 2001) 3.12
      fin_radius: 0.17                 # m; assumed
      fin_x: -1.15                     # m; assumed
      fin_max_angle_deg: 15.0          # deg; Fossen remus100 (MSS toolbox)
      fin_max_rate_deg: 100.0          # deg/s; assumed
      fin_time_constant: 0.1           # s; Fossen remus100 (MSS toolbox)
      fin_stall_angle_deg: 20.0        # deg; assumed, typical low-AR fin
      prop_diameter: 0.18              # m; assumed REMUS 0.14 scaled
      # prop_kt0: Fossen remus100 (MSS toolbox) Wageningen B3-0.718, P/D = 1
      prop_kt0: 0.4566                 # -; source above
      # prop_kq0: Fossen remus100 (MSS toolbox) Wageningen B3-0.718, P/D = 1
      prop_kq0: 0.07                   # -; source above
      prop_kt_jmax: 0.1798             # -; Fossen remus100 (MSS toolbox)
      prop_kq_jmax: 0.0312             # -; Fossen remus100 (MSS toolbox)
      prop_jmax: 0.6632                # -; Fossen remus100 (MSS toolbox)
      prop_kt_min: -0.05               # -; assumed: bounded windmilling drag
      prop_kq_min: -0.01               # -; assumed: bounded windmilling torque
      prop_wake_fraction: 0.056        # -; Fossen remus100 (MSS toolbox) V_a = 0.944 U
      prop_thrust_deduction: 0.1       # -; Fossen remus100 (MSS toolbox)
      prop_max_rps: 70.0               # rev/s; assumed 4200 rpm, about 10 kW
      prop_time_constant: 0.5          # s; assumed REMUS 1.0 s, torpedo 0.1 s
      prop_rotor_inertia: 0.004        # kg m^2; assumed
      # prop_handedness: assumed; -1 spins about -x so the hull rolls positive and f_y reads about
      # -g, as paper Fig. 3
      prop_handedness: -1              # -; source above
      # cover_drag_coefficient: assumed disk/cup-like drogue; sets the paper Fig. 3
      # dip near 1 s
      cover_drag_coefficient: 1.2      # -; source above
      cover_area: 0.0491               # m^2; assumed the frontal area pi*D^2/4
      water_density: 1025.0            # kg/m^3; sea water
      gravity: 9.80665                 # m/s^2; standard gravity (same g as the IMU model)
    scenario:
      # Launch scenario; t = 0 is tube exit = IMU power-on.
      # auv_attitude/core/simulation/vehicle_params.py ScenarioParams; sigma_* act with disperse.
      launch_speed: 10.0               # m/s; assumed u0 = 10 m/s (tune over 6-15)
      launch_depth: 20.0               # m; assumed
      tube_roll_deg: 0.0               # deg; assumed
      tube_pitch_deg: 0.0              # deg; assumed, horizontal tube
      tube_yaw_deg: 0.0                # deg; assumed
      tipoff_roll_rate_dps: 0.0        # deg/s; assumed p0 = 0
      # tipoff_pitch_rate_dps: assumed 1-sigma 3 deg/s; a nominal tip-off gives the
      # pitch wobble
      tipoff_pitch_rate_dps: 3.0       # deg/s; source above
      # tipoff_yaw_rate_dps: assumed 1-sigma 3 deg/s; a nominal tip-off gives the
      # yaw wobble
      tipoff_yaw_rate_dps: -3.0        # deg/s; source above
      motor_start_time: 0.3            # s; assumed
      cover_separation_time: 1.0       # s; assumed paper: about 1 s
      cover_separation_duration: 0.08  # s; assumed
      cover_impulse_pitch: 1.0         # N m s; assumed 1-3 N m s
      cover_impulse_yaw: -1.0          # N m s; assumed 1-3 N m s
      # fin_deploy_time: assumed at cover separation; no fin damping before it (the
      # roll transient)
      fin_deploy_time: 1.0             # s; source above
      # autopilot_enable_time: assumed late roll control gives the >100 deg roll of
      # paper Fig. 2
      autopilot_enable_time: 2.0       # s; source above
      duration: 20.0                   # s; paper: 20 s after launch
      dt: 0.001                        # s; design: RK4 at 1 ms
      sigma_launch_speed: 0.5          # m/s; assumed
      sigma_tipoff_rate_dps: 3.0       # deg/s; assumed N(0, 3 deg/s)
      sigma_cover_time: 0.05           # s; assumed t_sep 1.0 +- 0.05 s
      sigma_prop_torque_scale: 0.1     # -; assumed
      sigma_cover_impulse: 1.0         # N m s; assumed N(0, (1-3 N m s)^2)
    autopilot:
      # Roll/pitch/yaw autopilot: MSS pole placement Kp = M w^2, Kd = 2 zeta w M,
      # Ki = Kp w / integral_ratio. auv_attitude/core/simulation/vehicle_params.py AutopilotParams.
      # roll_omega: assumed: brings roll back within about 3 s of enable
      roll_omega: 6.0                     # rad/s; source above
      roll_zeta: 0.9                      # -; assumed: roll autopilot
      # pitch_omega: assumed: above 0.8-1.5 rad/s because the fin damping over-damps
      # the loop; settles by 4-5 s
      pitch_omega: 4.0                    # rad/s; source above
      pitch_zeta: 0.8                     # -; MSS SIMremus100
      yaw_omega: 4.0                      # rad/s; assumed, as pitch
      yaw_zeta: 0.8                       # -; MSS SIMremus100
      integral_ratio: 10.0                # -; MSS SIMremus100
      roll_integral_enable_deg: 15.0      # deg; assumed: roll autopilot
      # pitch_yaw_integral_enable_deg: assumed: no steady pitch/yaw load at neutral buoyancy; keeps
      # the transient out of the integrators
      pitch_yaw_integral_enable_deg: 1.0  # deg; source above
      integral_limit: 0.2                 # rad s; assumed
      torque_feedforward_gain: 1.0        # -; assumed
      hold_tube_attitude: true            # -; assumed: hold the tube pitch and yaw
      rate_hz: 200.0                      # Hz; assumed, typical digital autopilot loop
      min_schedule_speed: 2.0             # m/s; assumed
    # Node (auv_attitude/nodes/launch_sim.py LaunchSimParams; pacing: nodes/paced.py PacingParams)
    rate_hz: 100.0              # Hz, IMU sample rate (paper: 100 Hz); the dynamics step divides 1/rate
    real_time_factor: 1.0       # sim s per wall s; 0 = as fast as possible, lossless for subscribers
    seed: 0                     # seed of the sensor-error and dispersion draws
    sensor_errors: true         # apply the IMU error model (false: imu/data_raw = imu/data_true)
    disperse: false             # draw launch dispersions (scenario.*_sigma)
    frame_id: imu_link          # frame_id of the IMU messages (REP 145 default)
    world_frame_id: odom        # ENU world frame of ground_truth/pose (REP 105)
    # Start once the nodes started before it listen (the README starts launch_sim last), so
    # nothing is lost: an estimator and a recorder on imu/data_raw, the evaluator and the
    # recorder on ground_truth/pose (ros/node_params.py LAUNCH_SIM_NODE_DEFAULTS; bag_player's
    # defaults are 0 and none).  Alone: -p wait_for_subscribers:=0 -p "wait_for:=['ground_truth/pose=0']"
    wait_for_subscribers: 2     # wait for this many imu/data_raw subscribers before starting
    wait_for: ['ground_truth/pose=2']  # more start conditions '<topic>=<n>'
    wait_timeout: 30.0          # s, start anyway after this long (with a warning)
    block_size: 100             # samples per acknowledged block when real_time_factor = 0
    imu:
      # IMU error model (auv_attitude/core/simulation/imu_model.py, docs/IMU_MODEL.md).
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
      # Table 1's random noise: per_sample = white, drawn at every sample; per_run = one
      # N(0, noise^2) offset per axis drawn once per run (the paper does not say;
      # docs/IMU_MODEL.md section 3 on the default)
      gyro_noise_reading: per_run      # -; per_sample or per_run; source above
      accel_noise_reading: per_run     # -; per_sample or per_run; source above
      gyro_sampling: interval_mean # -; interval_mean (rotation over the interval / dt) or point
      r_imu: [0.0, 0.0, 0.05]     # m, IMU from body origin, FRD; assumed (docs/IMU_MODEL.md section 5)
      g: 9.80665                  # m/s^2, value of 1 g for mg/g conversions; standard gravity
      clip_to_range: true         # bool, saturate at full scale; typical MEMS IMU
      gyro_range: 2000.0          # deg/s, +-full scale per axis; typical MEMS IMU
      accel_range: 16.0           # g, +-full scale per axis; typical MEMS IMU
    mag:
      # Magnetometer beside the IMU (auv_attitude/core/simulation/mag_model.py,
      # docs/IMU_MODEL.md section 7): m = A R_bw (B_earth + B_tube(d)) + h + B_thruster(t) + n,
      # tesla, FRD; published on imu/mag in FLU. SI units.
      enabled: true               # -; a magnetometer (false: none, no imu/mag); design
      rate_hz: 50.0               # Hz, at most the IMU rate; assumed, MEMS magnetometers 10-100 Hz
      # The earth field at the place: assumed mid-latitude (25-65 uT, dip 60-70 deg at 45-60 deg)
      total_intensity: 5.0e-05    # T; source above
      inclination_deg: 60.0       # deg, dip, positive down (NED); source above
      declination_deg: 0.0        # deg, east of true north; assumed 0, the estimators' default
      noise: 3.0e-07              # T, white, 1-sigma per axis and sample; MEMS datasheets 0.1-0.6 uT
      hard_iron: 1.0e-06          # T, 1-sigma per axis, drawn per run; assumed small
      soft_iron: 0.01             # -, 1-sigma of each symmetric term of A - I, per run; assumed
      # The launch tube's steel: tube_fraction * F in a direction drawn per run, times
      # exp(-d / tube_decay_length), d the distance from the tube mouth
      tube_disturbance: true      # -; false: no tube field (the undisturbed case)
      tube_fraction: 0.5          # -, of the total intensity at the mouth; assumed
      tube_decay_length: 2.0      # m; assumed, a few tube diameters
      # The motor current's body-fixed field from scenario.motor_start_time, with a slow ripple
      thruster_disturbance: true  # -; false: no thruster field (the undisturbed case)
      thruster_field: 2.0e-06     # T, direction drawn per run; assumed, tens of A at decimetres
      thruster_ripple: 0.1        # -, relative amplitude of the ripple; assumed
      thruster_ripple_hz: 0.5     # Hz, phase drawn per run; assumed, slow load changes
