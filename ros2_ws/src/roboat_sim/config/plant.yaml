# Parameters of the plant node (roboat_sim.plant_node.PlantNode), every key at its default.
#
# Generated from roboat_sim.plant_config.PARAM_SPECS by `python -m roboat_bringup.docgen`: do not
# edit by hand. Change the spec and re-run the command (tests/unit/test_node_yaml.py fails when this
# file is stale).
#
# Tags:
#   [TEAM]      a fact of the whole team: the orchestrator's team plan sets it for every node; a
#               node started by hand must be given the team's value.
#   [DERIVED]   the orchestrator derives it for each run; started by hand, set it yourself.
#   [ADVANCED]  a tuning or research key: leave it unless you know why to change it.
/**:
  ros__parameters:
    # the truth plant's module parameter YAML ('' = roboat_model's installed module.yaml; in a run,
    # the team's --module-params unless set): a plant whose modules differ from the controllers'
    # model; it may add the quadratic drag keys x_uu_ns2_per_m2, y_vv_ns2_per_m2, n_rr_nms2_per_rad2
    # (plant only; roboat_sim/config/module_truth_example.yaml)
    module_params_file: ""

    # [DERIVED] structure layout: a preset (series3, parallel3, canal65, single), 'LxW' or 'squareN'
    layout: parallel3

    # [DERIVED] layout as text rows (front row first; L leader, F follower, . empty); overrides
    # layout when not empty
    # Left out: a parameter file cannot give an empty string array (rcl cannot type it); the node's
    # default is empty.
    # layout_rows: []

    # the plant's structure dynamics: the paper's scaling laws (the controllers' model) or the
    # composite rigid body
    # One of: paper, composite.
    structure_model: paper

    # constant water current [v_x, v_y] in map: the hydrodynamic terms act on the velocity relative
    # to the water, the sensors measure the motion over ground
    # [m/s]
    current_mps: [0.0, 0.0]

    # [DERIVED] the water and the weather (roboat_sim.environment, docs/model.md, 'The
    # environment'): none (calm water, the controllers' model), calm, harbour (gusting light breeze,
    # chop, a weak varying current) or canal (a current along the channel, light wind); any but none
    # sets the current, so current_mps must then stay [0, 0]
    # One of: none, calm, harbour, canal.
    environment: none

    # [DERIVED] the channel's centreline [x0, y0, x1, y1, ...] in map, from a scenario whose walls
    # are two banks ([] = open water): the environment's current follows it, faster in the middle
    # [m]
    channel_centreline_m: []

    # [DERIVED] the channel's half width (with channel_centreline_m)
    # [m] Range [0, inf].
    channel_half_width_m: 0.0

    # [ADVANCED] manufacturing spread: each module's mass and drag terms times factors drawn from
    # N(1, spread) clipped to [0.5, 1.5], seeded from seed apart from the noise (composite model;
    # the paper's model takes the mean factors)
    # Range [0, 0.5].
    module_spread: 0.0

    # [DERIVED] lockstep: publish /clock and advance when every robot commanded the period;
    # realtime: step on the wall clock with the latest commands
    # One of: lockstep, realtime.
    mode: lockstep

    # [TEAM] control rate (one period = one lockstep step)
    # [Hz] Range [0.1, 1000].
    control_rate_hz: 10.0

    # [ADVANCED] largest internal integration step (must divide the control period)
    # [s] Range [1e-05, 1].
    integration_dt_s: 0.02

    # IMU sample rate (an integer multiple of control_rate_hz in lockstep)
    # [Hz] Range [0.1, 2000].
    imu_rate_hz: 50.0

    # LiDAR-NDT odometry rate (an integer multiple of control_rate_hz in lockstep)
    # [Hz] Range [0.1, 2000].
    odom_rate_hz: 10.0

    # [DERIVED] sensor and actuation noise: paper (the paper's N(0, s I3) read as standard
    # deviations), paper_covariance (read as covariances), none, or custom (the noise_* parameters)
    # One of: paper, paper_covariance, none, custom.
    noise_preset: paper

    # [ADVANCED] LiDAR-NDT position noise (x, y in map), 1 sigma (noise_preset custom only)
    # [m] Range [0, 100].
    noise_odom_position_std_m: 0.02

    # [ADVANCED] LiDAR-NDT heading noise, 1 sigma (noise_preset custom only)
    # [rad] Range [0, 100].
    noise_odom_yaw_std_rad: 0.01

    # [ADVANCED] LiDAR odometry body velocity noise (u, v), 1 sigma (noise_preset custom only)
    # [m/s] Range [0, 100].
    noise_odom_linear_velocity_std_mps: 0.1

    # [ADVANCED] LiDAR odometry yaw-rate noise, 1 sigma (noise_preset custom only)
    # [rad/s] Range [0, 100].
    noise_odom_yaw_rate_std_radps: 0.1

    # [ADVANCED] IMU yaw-rate (gyro z) noise, 1 sigma (noise_preset custom only)
    # [rad/s] Range [0, 100].
    noise_imu_yaw_rate_std_radps: 0.1

    # [ADVANCED] IMU specific-force noise (x, y), 1 sigma (noise_preset custom only)
    # [m/s^2] Range [0, 100].
    noise_imu_accel_std_mps2: 0.03

    # [ADVANCED] actuation noise on each module's force X, Y, 1 sigma, drawn once per control period
    # (noise_preset custom only)
    # [N] Range [0, 100].
    noise_actuation_force_std_n: 0.1

    # [ADVANCED] actuation noise on each module's yaw torque N, 1 sigma, drawn once per control
    # period (noise_preset custom only)
    # [N m] Range [0, 100].
    noise_actuation_torque_std_nm: 0.1

    # [ADVANCED] first-order thruster lag time constant (0 = no lag)
    # [s] Range [0, 60].
    thruster_time_constant_s: 0.0

    # watchdog: a robot's thrusters go to zero when its newest valid command is older than this
    # (simulated time in lockstep)
    # [s] Range [0.001, 3600].
    command_timeout_s: 0.5

    # [ADVANCED] wall-clock wait for the period's commands before stepping without the missing ones
    # (logged and counted)
    # [s] Range [0.001, 3600].
    lockstep_timeout_s: 2.0

    # [DERIVED] seed of the plant's noise generator (all noise); the module spread draws from its
    # own generator seeded [seed, 1]
    # Range [0, inf].
    seed: 0

    # [DERIVED] initial pose [x, y, psi] of the structure's centre of mass in map
    # [m, m, rad]
    initial_pose: [0.0, 0.0, 0.0]

    # [DERIVED] simulated time after which the plant stops stepping and reports finished (0 =
    # unlimited)
    # [s] Range [0, inf].
    duration_s: 0.0

    # [DERIVED] start integrating at once; false = wait for the /sim/start service
    autostart: true

    # [DERIVED] matched subscriptions every imu and lidar/odom publisher needs before the plant
    # starts (2 with a recorder: the EKF and the recorder), so no robot misses t0
    # Range [1, inf].
    start_min_subscribers: 1

    # [DERIVED] injected thruster failures 'ROBOT:NAME@T': from the first period starting at or
    # after T [s] that thruster produces no force (run --fault thruster:...;
    # roboat_sim.plant_faults)
    # Left out: a parameter file cannot give an empty string array (rcl cannot type it); the node's
    # default is empty.
    # fault_thrusters: []

    # [DERIVED] injected sensor dropouts 'ROBOT:imu|odom@T1-T2': that robot's samples of that sensor
    # stamped in [T1, T2) [s] are not published (run --fault dropout:...)
    # Left out: a parameter file cannot give an empty string array (rcl cannot type it); the node's
    # default is empty.
    # fault_dropouts: []
