# EKF node (roboat_estimation/ekf_node.py), one per robot, in its namespace r<k>.
# Every key is a declared parameter: roboat_estimation/ekf_config.py (PARAM_SPECS) holds the
# ranges and longer descriptions. Noise defaults are the plant's 'paper' preset: the paper's
# N(0, 0.1 I3) and N(0, 0.03 I3) read as standard deviations (0.1 and 0.03); NDT pose 0.02 m, 0.01 rad.
/**:
  ros__parameters:
    control_rate_hz: 10.0                 # [Hz] ekf/odom and ekf/accel are stamped at k / control_rate_hz
    sensor_qos: "reliable"                # [-] reliable | best_effort (to match a best-effort driver)
    covariance_source: "message"          # [-] message | config (the *_std_* below, for bogus driver covariances)
    use_odom_twist: true                  # [-] fuse the odometry twist (u, v, r) as well as its pose

    # Measurement noise, 1 sigma (used with covariance_source: config)
    odom_position_std_m: 0.02             # [m] odometry x, y
    odom_yaw_std_rad: 0.01                # [rad] odometry heading
    odom_linear_velocity_std_mps: 0.1       # [m/s] odometry twist u, v
    odom_yaw_rate_std_radps: 0.1          # [rad/s] odometry twist r
    imu_yaw_rate_std_radps: 0.1           # [rad/s] gyro z
    imu_accel_std_mps2: 0.03              # [m/s^2] accelerometer x, y

    # Process model: constant body acceleration driven by white jerk of this power spectral density,
    # about (change of the acceleration per control period)^2 / T
    jerk_psd_linear: 0.003                # [m^2/s^5] on u_dot, v_dot (0.017 m/s^2 per 0.1 s)
    jerk_psd_yaw: 0.002                   # [rad^2/s^5] on r_dot (0.014 rad/s^2 per 0.1 s)

    # Gates on the innovation's Mahalanobis distance, before the update (0 = no gate)
    odom_pose_gate: 5.0                   # [-] (sigma) odometry pose, 3 dof
    odom_twist_gate: 5.0                  # [-] (sigma) odometry twist, 3 dof
    imu_gate: 6.0                         # [-] (sigma) IMU yaw rate and specific force, 3 dof

    # Timing (stamp time unless said otherwise)
    imu_timeout_s: 0.25                   # [s] not waited for, and unhealthy, once this much behind the newest sensor
    odom_timeout_s: 0.25                  # [s] the same for the odometry (must exceed 1 / control_rate_hz)
    sync_grace_s: 0.25                    # [s] wall clock: longest wait for a lost sample of a live sensor
    history_s: 1.0                        # [s] late measurements up to this old are re-processed, older rejected
    reinit_after_s: 5.0                   # [s] no odometry pose fused this long -> the next fix re-initialises

    # Initial uncertainty of what the first odometry fix does not give
    init_velocity_std_mps: 1.0            # [m/s] u, v (only when the twist is not fused)
    init_yaw_rate_std_radps: 0.5          # [rad/s] r (only when the twist is not fused)
    init_accel_std_mps2: 0.3              # [m/s^2] u_dot, v_dot
    init_yaw_accel_std_radps2: 0.3        # [rad/s^2] r_dot

    diagnostics_rate_hz: 1.0              # [Hz] /diagnostics, on the node's clock
