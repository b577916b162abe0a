# Follower node (roboat_follower/follower_node.py): one per follower robot, in namespace r<k>.
# Every key is a declared parameter (roboat_follower/follower_config.py: PARAM_SPECS).
/**:
  ros__parameters:
    module_params_file: ""          # [path] module parameter YAML; "" = roboat_model's installed config/module.yaml
    control_rate_hz: 10.0           # [Hz] nominal control rate: the law's period T = 1 / control_rate_hz
    robots: 3                       # [-] N, robots in the structure including the leader (Assumption 1)
    structure_length_m: 2.7         # [m] l*a, the structure's length along x (Assumption 1)
    structure_width_m: 0.45         # [m] w*b, the structure's width along y (Assumption 1)
    structure_second_moments_m2: [] # [m^2] (sum rx^2, sum ry^2) of the module offsets about the centre of mass; [] = a full l x w rectangle's (Assumption 1); the orchestrator sets it from the layout
    law: "paper"                    # [-] paper: exact solution of the paper's law over each period; discrete: share update with convergence_gain
    convergence_gain: 1.0           # [-] law discrete: fraction of the way to S/N per period, in (0, 1]; 1 = deadbeat agreement
    structure_model: "paper"        # [-] followers' structure model: paper (eqs. Nmassmatrix, Ndrag) or modules (N x the module; exact with a composite plant)
    moment_correction: true         # [bool] structure_model paper: subtract the moment of the followers' answers to a rotation (false = the paper's law verbatim: unstable yaw)
    model_scale: 1.0                # [-] alpha: followers' model = alpha x structure_model (sensitivity studies; diverges for alpha >= N/(N-1))
    allocation_priority: "scale"    # [-] out-of-reach wrench: scale (keep direction), torque or force first
    estimate_timeout_s: 0.5         # [s] an estimate older than this on the node clock is stale: decay to zero
    decay_time_s: 0.5               # [s] time constant of the decay to zero on a NaN or stale estimate
    baseline: "none"                # [-] none = the communication-free law; oracle / passive = experiment baselines outside it
    oracle_grace_s: 0.5             # [s] baseline oracle: wall-clock wait for the leader's wrench of a stamp
