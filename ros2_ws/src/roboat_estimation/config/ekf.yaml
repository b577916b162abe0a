# Parameters of the ekf node (roboat_estimation.ekf_node.EkfNode), every key at its default.
#
# Generated from roboat_estimation.ekf_config.PARAM_SPECS by `python -m roboat_bringup.docgen`: do
# not edit by hand. Change the spec and re-run the command (tests/unit/test_node_yaml.py fails when
# this file is stale).
#
# Tags:
#   [TEAM]      a fact of the whole team: the orchestrator's team plan sets it for every node; a
#               node started by hand must be given the team's value.
#   [DERIVED]   the orchestrator derives it for each run; started by hand, set it yourself.
#   [ADVANCED]  a tuning or research key: leave it unless you know why to change it.
/**:
  ros__parameters:
    # [TEAM] rate of ekf/odom and ekf/accel; boundaries are k * 1/rate
    # [Hz] Range [0.1, 1000].
    control_rate_hz: 10.0

    # reliability of the imu and lidar/odom subscriptions (best_effort matches a best-effort driver)
    # One of: reliable, best_effort.
    sensor_qos: reliable

    # noise of each measurement: the message's covariance, or the *_std_* parameters below (for
    # drivers whose covariances are bogus)
    # One of: message, config.
    covariance_source: message

    # fuse the odometry's twist (u, v, r) as well as its pose
    use_odom_twist: true

    # odometry position noise (x, y), 1 sigma
    # [m] Range [1e-06, inf].
    odom_position_std_m: 0.02

    # odometry heading noise, 1 sigma
    # [rad] Range [1e-06, inf].
    odom_yaw_std_rad: 0.01

    # odometry twist noise (u, v), 1 sigma
    # [m/s] Range [1e-06, inf].
    odom_linear_velocity_std_mps: 0.1

    # odometry twist noise (r), 1 sigma
    # [rad/s] Range [1e-06, inf].
    odom_yaw_rate_std_radps: 0.1

    # gyro z noise, 1 sigma
    # [rad/s] Range [1e-06, inf].
    imu_yaw_rate_std_radps: 0.1

    # accelerometer x, y noise, 1 sigma
    # [m/s^2] Range [1e-06, inf].
    imu_accel_std_mps2: 0.03

    # [ADVANCED] power spectral density of the white jerk driving u_dot and v_dot
    # [m^2/s^5] Range [1e-09, inf].
    jerk_psd_linear: 0.003

    # [ADVANCED] power spectral density of the white yaw jerk driving r_dot
    # [rad^2/s^5] Range [1e-09, inf].
    jerk_psd_yaw: 0.002

    # [ADVANCED] Mahalanobis gate of the odometry pose (3 dof); 0 disables it
    # Range [0, inf].
    odom_pose_gate: 5.0

    # [ADVANCED] Mahalanobis gate of the odometry twist (3 dof); 0 disables it
    # Range [0, inf].
    odom_twist_gate: 5.0

    # [ADVANCED] Mahalanobis gate of the IMU (yaw rate, specific force x, y); 0 disables it
    # Range [0, inf].
    imu_gate: 6.0

    # [ADVANCED] the IMU is not waited for when its newest stamp is this much older than the newest
    # stamp of any sensor (stamp time); also its health timeout
    # [s] Range [0, inf].
    imu_timeout_s: 0.25

    # [ADVANCED] the same for the odometry
    # [s] Range [0, inf].
    odom_timeout_s: 0.25

    # [ADVANCED] realtime: wall-clock bound on waiting for a live sensor to reach a boundary (a lost
    # sample); the boundary is then published without it. With use_sim_time (lockstep) a boundary
    # waits for every live sensor, so that a late sample cannot change the run; the plant's lockstep
    # timeout bounds the wait
    # [s] Range [0, 10].
    sync_grace_s: 0.25

    # [ADVANCED] a measurement at most this much older than the last published boundary is fused by
    # re-processing the stored history; older ones are rejected
    # [s] Range [0, 10].
    history_s: 1.0

    # [ADVANCED] with no odometry pose fused for this long, the next valid fix re-initialises the
    # filter
    # [s] Range [0, inf].
    reinit_after_s: 5.0

    # [ADVANCED] initial u, v uncertainty when the twist is not fused
    # [m/s] Range [1e-06, inf].
    init_velocity_std_mps: 1.0

    # [ADVANCED] initial r uncertainty when the twist is not fused
    # [rad/s] Range [1e-06, inf].
    init_yaw_rate_std_radps: 0.5

    # [ADVANCED] initial u_dot, v_dot uncertainty
    # [m/s^2] Range [1e-06, inf].
    init_accel_std_mps2: 0.3

    # [ADVANCED] initial r_dot uncertainty
    # [rad/s^2] Range [1e-06, inf].
    init_yaw_accel_std_radps2: 0.3

    # rate of the diagnostics (node clock)
    # [Hz] Range [0.01, 100].
    diagnostics_rate_hz: 1.0
