# The plant node (/sim/plant, roboat_sim.plant_node). Every key is a declared parameter
# (roboat_sim.plant_config.PARAM_SPECS); the values here are the defaults.
#
# Noise preset "paper": the paper's N(0, 0.1 I3) on measured velocities and actuation and
# N(0, 0.03 I3) on accelerations, read as STANDARD DEVIATIONS 0.1 and 0.03 (why: roboat_sim/noise.py;
# preset "paper_covariance" reads them as covariances, std 0.316 and 0.173). The NDT pose noise is
# not in the paper (0.02 m, 0.01 rad). The noise_* keys below are standard deviations (1 sigma),
# used only with noise_preset: custom; their defaults equal the paper preset.
/**:
  ros__parameters:
    module_params_file: ""            # [path] module parameter YAML; "" = roboat_model's installed config/module.yaml
    layout: "parallel3"               # [-] preset (series3, parallel3, canal65, single) or "LxW"
    # layout_rows: ["FLF"]           # [-] text rows, front first (L leader, F follower, . empty); overrides layout when
                                      #     given. Left out by default: a ROS parameter file cannot hold an empty array.
    structure_model: "paper"          # [-] paper (the controllers' model) | composite (rigid-body sum of the modules)
    mode: "lockstep"                  # [-] lockstep (publishes /clock, waits for every robot) | realtime (wall clock)
    control_rate_hz: 10.0             # [Hz] control rate: one lockstep step per period
    integration_dt_s: 0.02            # [s] largest internal Gauss-Legendre step (order 4: 0.02 s is ~1e-9 accurate here); must divide the control period
    imu_rate_hz: 50.0                 # [Hz] IMU rate; an integer multiple of control_rate_hz in lockstep
    odom_rate_hz: 10.0                # [Hz] LiDAR-NDT odometry rate; an integer multiple of control_rate_hz in lockstep
    noise_preset: "paper"             # [-] paper | none | custom (the noise_* keys)
    noise_odom_position_std_m: 0.02             # [m] NDT position noise (x, y), 1 sigma
    noise_odom_yaw_std_rad: 0.01                # [rad] NDT heading noise, 1 sigma
    noise_odom_linear_velocity_std_mps: 0.1                  # [m/s] odometry u, v noise, 1 sigma
    noise_odom_yaw_rate_std_radps: 0.1                       # [rad/s] odometry yaw-rate noise, 1 sigma
    noise_imu_yaw_rate_std_radps: 0.1                        # [rad/s] IMU gyro z noise, 1 sigma
    noise_imu_accel_std_mps2: 0.03                           # [m/s^2] IMU specific force x, y noise, 1 sigma
    noise_actuation_force_std_n: 0.1                         # [N] each module's X, Y noise, 1 sigma, held over a period
    noise_actuation_torque_std_nm: 0.1                       # [N m] each module's yaw torque noise, 1 sigma, held over a period
    thruster_time_constant_s: 0.0     # [s] first-order thruster lag; 0 = none
    command_timeout_s: 0.5            # [s] watchdog: zero a robot's thrusters when its newest valid command is older (sim time in lockstep)
    lockstep_timeout_s: 2.0           # [s] wall-clock wait for a period's commands before stepping without the missing ones
    seed: 0                           # [-] seed of the plant's one random generator
    initial_pose: [0.0, 0.0, 0.0]     # [m, m, rad] initial x, y, psi of the structure's centre of mass in map
    duration_s: 0.0                   # [s] simulated time after which the plant stops and reports finished; 0 = unlimited
    autostart: true                   # [-] start by itself once the robots are connected; false = wait for /sim/start
    start_min_subscribers: 1          # [-] matched subscribers every imu and lidar/odom publisher needs before starting (2 with a recorder)
