# Parameters of the leader node (roboat_leader.leader_node.LeaderNode), every key at its default.
#
# Generated from roboat_leader.leader_config.PARAM_SPECS by `python -m roboat_bringup.docgen`: do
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
    # [TEAM] module parameter YAML (empty = roboat_model's installed default)
    module_params_file: ""

    # [TEAM] control rate: one solve per ekf/odom estimate; the horizon's step is 1/rate
    # [Hz] Range [0.1, 1000].
    control_rate_hz: 10.0

    # [TEAM] N, robots in the structure (paper Assumption 1)
    # Range [1, inf].
    robots: 3

    # [TEAM] l*a, the structure's length along its x axis (Assumption 1)
    # [m] Range [0.001, inf].
    structure_length_m: 2.7

    # [TEAM] w*b, the structure's width along its y axis (Assumption 1)
    # [m] Range [0.001, inf].
    structure_width_m: 0.45

    # [TEAM] the structure's (sum rx^2, sum ry^2) of the module offsets about its centre of mass,
    # one pair for the whole structure (the orchestrator sets it from the layout); empty = a full l
    # x w rectangle's, from Assumption 1
    # [m^2]
    structure_second_moments_m2: []

    # [DERIVED] r_1.x: leader module centre minus the structure's centre of mass, body x (from the
    # layout: the only robot told its position)
    # [m]
    leader_offset_x_m: 0.0

    # [DERIVED] r_1.y: the same along body y
    # [m]
    leader_offset_y_m: 0.0

    followers:
      # [DERIVED] paper: the paper's law solved exactly over each period; fixed_gain: the share
      # update with share_gain per period; margin: the paper's law with the followers' loop gain
      # capped at loop_gain (the same as paper for N <= 1 / (1 - loop_gain)) (the followers' own
      # value, copied by the team plan)
      # One of: paper, fixed_gain, margin.
      law: paper

      # [DERIVED] [ADVANCED] law fixed_gain: g, the fraction of the way to S/N per period (1 =
      # deadbeat agreement between followers) (the followers' own value, copied by the team plan)
      # Range [1e-06, 1].
      share_gain: 1.0

      # [DERIVED] law margin: L*, the followers' loop gain at most; the team is stable while the
      # followers' model is below 1 / L* x the truth, and they carry L* x (model / truth) of the
      # thrust (the followers' own value, copied by the team plan)
      # Range [0.01, 0.999].
      loop_gain: 0.8

      # [DERIVED] the structure model a follower believes: paper_corrected (the paper's scaling
      # laws, yaw row corrected for the moment of the followers' answers to a rotation),
      # paper_verbatim (the paper's law as written: unstable team yaw), modules (N x the module
      # model: exact with a composite plant) (the followers' own value, copied by the team plan)
      # One of: paper_corrected, paper_verbatim, modules.
      model: paper_corrected

      # [DERIVED] [ADVANCED] alpha: the followers' model is alpha x model (sensitivity studies; the
      # law diverges for alpha >= N/(N-1)) (the followers' own value, copied by the team plan)
      # Range [0.01, 100].
      model_scale: 1.0

      # [DERIVED] none: the model as given; manoeuvre: the whole team first applies a known wrench
      # (a doublet per axis, roboat_model.identification) and every robot fits its model's scale per
      # axis from its own motion; the mission starts after it (lockstep) (the followers' own value,
      # copied by the team plan)
      # One of: none, manoeuvre.
      identification: none

      # [DERIVED] none: the communication-free law; oracle: apply the leader's wrench from
      # /baseline/leader_wrench; passive: apply nothing (experiment baselines outside the
      # communication-free system) (the followers' own value, copied by the team plan)
      # One of: none, oracle, passive.
      baseline: none

    # prediction horizon (a whole number of control periods)
    # [s] Range [0.001, inf].
    horizon_s: 4.0

    # Q_m, per-robot stage weights on e = q - q_r for x, y, psi, u, v, r (Q = N Q_m)
    # [1/m^2, 1/m^2, 1/rad^2, s^2/m^2, s^2/m^2, s^2/rad^2]
    q_m_diag: [20.0, 20.0, 20.0, 40.0, 40.0, 40.0]

    # R_m = R, weights on the thrusts left, right, anterior, rear (on f - f_ref with the
    # feed-forward)
    # [1/N^2]
    r_m_diag: [1.0, 1.0, 1.0, 1.0]

    # Q_Nm, per-robot terminal weights (Q_N = N Q_Nm)
    # [as q_m_diag]
    q_nm_diag: [20.0, 20.0, 20.0, 40.0, 40.0, 40.0]

    # [ADVANCED] S_m, per-robot weight on the move the leader is about to make, f_0 - f_prev, f_prev
    # the thrusts applied in the period just ended (S = N S_m, as Q = N Q_m: the NMPC's answer to
    # its initial state's noise grows with Q, and so must what holds it back). Why: the estimate's
    # noise enters the NMPC's initial state every period (at N = 65 mostly the yaw rate's, times the
    # leader's 4 m lever arm to the centre), and the NMPC answers it period by period
    # (leader_force_sd_n; design.md, 'The leader'). 0 = the paper's cost, the default: on canal65
    # 0.1 took the force sd 4.8 -> 3.4 N but the heading 5.3 -> 5.8 deg (docs/results.md,
    # 2026-12-18)
    # [1/N^2] Range [0, inf].
    thrust_change_weight: 0.0

    # [ADVANCED] penalise f - f_ref instead of f, f_ref = the leader's share of the reference's
    # wrench M_g nu_dot_r + C_g nu_r + D_g nu_r while the modelled followers lag, allocated (removes
    # the steady offset); false = the paper's cost
    thrust_feedforward: true

    # wrench: the leader estimates the unmodelled wrench on the structure (model error, current,
    # wind) and predicts with it, so a constant one leaves no steady tracking error (offset-free;
    # roboat_leader.disturbance); none: the paper's NMPC, which predicts with its model alone
    # One of: wrench, none.
    disturbance_model: wrench

    # [ADVANCED] disturbance_model wrench: the time constant with which the estimate follows the
    # one-period prediction error (longer: less estimation noise, slower)
    # [s] Range [0.1, 600].
    disturbance_time_constant_s: 2.0

    # [ADVANCED] sqp = CasADi sqpmethod with the Gauss-Newton Hessian (the cost's own Hessian; it
    # leaves out the dynamics' curvature), sqp_exact = the same with the exact Hessian, fatrop,
    # ipopt
    # One of: sqp, sqp_exact, fatrop, ipopt.
    solver: sqp

    # [ADVANCED] QP solver of sqp / sqp_exact: hpipm (Riccati, exploits the stage structure) or qrqp
    # (sparse active set)
    # One of: hpipm, qrqp.
    qp_solver: hpipm

    # [ADVANCED] solver iterations per solve; reaching it is a limited solve (falls back)
    # Range [1, inf].
    max_iter: 20

    # [ADVANCED] largest dynamics gap accepted (sqp*, fatrop: tol_pr; ipopt: constr_viol_tol)
    # [m, rad, m/s, rad/s] Range [1e-12, inf].
    tol_primal: 1.0e-06

    # [ADVANCED] stationarity tolerance, on the objective divided by N (sqp*: tol_du; fatrop, ipopt:
    # tol)
    # Range [1e-12, inf].
    tol_dual: 0.01

    # [ADVANCED] RK4 steps per control period in the prediction model
    # Range [1, 20].
    rk4_substeps: 1

    # control periods the shifted previous plan may stand in for failed solves before the safe hold
    # (zero thrust)
    # Range [0, inf].
    max_fallback_steps: 10

    # an ekf/odom estimate whose stamp differs from the node clock by more than this makes the
    # leader hold (zero thrust)
    # [s] Range [0.001, inf].
    estimate_timeout_s: 0.5

    # file = reference_file (then published latched on /r1/reference so it is recorded); topic =
    # subscribe /r1/reference (a planner publishes it)
    # One of: file, topic.
    reference_source: file

    # [DERIVED] reference CSV t,x,y,psi,u,v,r of the centre of mass (reference_source file; the
    # run's reference.csv)
    reference_file: ""

    # [DERIVED] ROS time of the file reference's t = 0 (topic mode: the message's header.stamp);
    # negative = the stamp of the first estimate (real-time runs, wall-clock stamps)
    # [s]
    reference_start_s: 0.0

    # [ADVANCED] publish nmpc/path every n-th control period (the path is 41 poses: building and
    # sending it each period costs more than the solve)
    # Range [1, 1000].
    path_every_n: 5

    # rate of the diagnostics (node clock)
    # [Hz] Range [0.01, 100].
    diagnostics_rate_hz: 1.0
