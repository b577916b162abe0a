# The leader's NMPC node (roboat_leader.leader_node, /r1/leader). Every key is declared in
# roboat_leader/leader_config.py (PARAM_SPECS: units, ranges, descriptions). The orchestrator
# overrides robots, structure_*, leader_offset_* and reference_* from the scenario and layout.
/**:
  ros__parameters:
    module_params_file: ""          # [path] module parameter YAML; "" = roboat_model's installed module.yaml
    control_rate_hz: 10.0           # [Hz] one solve per ekf/odom estimate; the horizon's step is 1/rate
    robots: 3                       # [-] N, robots in the structure (Assumption 1)
    structure_length_m: 2.7         # [m] l*a, the structure's length along x
    structure_width_m: 0.45         # [m] w*b, the structure's width along y
    structure_second_moments_m2: [] # [m^2] (sum rx^2, sum ry^2) of the module offsets about the centre of mass; [] = a full l x w rectangle's (Assumption 1); the orchestrator sets it from the layout
    leader_offset_x_m: 0.0          # [m] r_1.x, leader module centre minus the centre of mass (body x)
    leader_offset_y_m: 0.0          # [m] r_1.y, the same along body y
    horizon_s: 4.0                  # [s] prediction horizon, a whole number of control periods (40 at 10 Hz)
    # Weights (diagonals; YAML holds no matrices). Q = N Q_m, R = R_m, Q_N = N Q_Nm (paper).
    q_m_diag: [20.0, 20.0, 20.0, 40.0, 40.0, 40.0]   # [1/m^2, 1/m^2, 1/rad^2, s^2/m^2, s^2/m^2, s^2/rad^2] on x, y, psi, u, v, r
    r_m_diag: [1.0, 1.0, 1.0, 1.0]                   # [1/N^2] on the thrusts left, right, anterior, rear (f - f_ref)
    q_nm_diag: [20.0, 20.0, 20.0, 40.0, 40.0, 40.0]  # [as q_m_diag] terminal weights
    structure_model: paper          # [-] the NMPC's structure dynamics: paper | composite (rigid-body sum); the orchestrator sets the plant's
    team_model: consensus           # [-] followers in the model: consensus (lagged, as their law) | team (N B f at once) | leader_only (B f)
    follower_law: paper             # [-] consensus model: the followers' law, paper | discrete (must match the followers' 'law')
    follower_convergence_gain: 1.0  # [-] consensus model with follower_law discrete: the followers' convergence_gain
    follower_model_scale: 1.0       # [-] consensus model: the followers' model_scale alpha (sets their lag and steady share)
    follower_moment_correction: true  # [bool] consensus model: the followers correct their yaw row (their moment_correction); the NMPC then models the corrected team yaw
    follower_moment_lag_s: 0.0      # [s] consensus model with the moment correction: 0 = the followers' answers to a rotation act at once; > 0 = a yaw-moment state lagging by this time constant (0.6 best for 3 modules, worse for canal65: roboat_leader README)
    thrust_feedforward: true        # [bool] penalise f - f_ref (the reference's steady thrust) instead of f
    feedforward_follower_lag: true  # [bool] consensus model: f_ref is the leader's share while the modelled followers lag (false: the steady share)
    solver: sqp                     # [-] sqp (Gauss-Newton SQP) | sqp_exact | fatrop | ipopt
    qp_solver: hpipm                # [-] QP solver of sqp / sqp_exact: hpipm | qrqp
    max_iter: 20                    # [-] iterations per solve; reaching it is a limited solve (falls back)
    tol_primal: 1.0e-6              # [m, rad, m/s, rad/s] largest dynamics gap accepted
    tol_dual: 1.0e-2                # [-] stationarity tolerance on the cost divided by N
    rk4_substeps: 1                 # [-] RK4 steps per control period in the prediction
    max_fallback_steps: 10          # [periods] the shifted previous plan stands in for failed solves at most this long, then zero thrust
    estimate_timeout_s: 0.5         # [s] an estimate further than this from the node clock makes the leader hold
    reference_source: file          # [-] file (then published latched on /r1/reference) | topic (subscribe /r1/reference)
    reference_file: ""              # [path] CSV t,x,y,psi,u,v,r of the centre of mass (required with reference_source file)
    reference_start_s: 0.0          # [s] ROS time of the file reference's t = 0; negative = the first estimate's stamp (real-time runs)
    publish_oracle_wrench: false    # [bool] baseline only: also publish the wrench on /baseline/leader_wrench
    path_every_n: 5                 # [-] publish nmpc/path every n-th control period (2 Hz at 10 Hz)
    diagnostics_rate_hz: 1.0        # [Hz] diagnostics rate (node clock)
