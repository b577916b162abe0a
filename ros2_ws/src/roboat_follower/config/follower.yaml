# Parameters of the follower node (roboat_follower.follower_node.FollowerNode), every key at its
# default.
#
# Generated from roboat_follower.follower_config.PARAM_SPECS by `python -m roboat_bringup.docgen`:
# do not edit by hand. Change the spec and re-run the command (tests/unit/test_node_yaml.py fails
# when this file is stale).
#
# Tags:
#   [TEAM]      a fact of the whole team: the orchestrator's team plan sets it for every node; a
#               node started by hand must be given the team's value.
#   [DERIVED]   the orchestrator derives it for each run; started by hand, set it yourself.
#   [ADVANCED]  a tuning or research key: leave it unless you know why to change it.
/**:
  ros__parameters:
    # [TEAM] module parameter YAML ('' = roboat_model's installed module.yaml)
    module_params_file: ""

    # [TEAM] control rate: the nominal period T of the law
    # [Hz] Range [0.1, 1000].
    control_rate_hz: 10.0

    # [TEAM] N: robots in the structure, leader included (Assumption 1)
    # Range [2, 1000].
    robots: 3

    # [TEAM] l*a: the structure's length along x (Assumption 1)
    # [m] Range [0.01, inf].
    structure_length_m: 2.7

    # [TEAM] w*b: the structure's width along y (Assumption 1)
    # [m] Range [0.01, inf].
    structure_width_m: 0.45

    # [TEAM] the structure's (sum rx^2, sum ry^2) of the module offsets about its centre of mass,
    # one pair for the whole structure (the orchestrator sets it from the layout); empty = a full l
    # x w rectangle's, from Assumption 1
    # [m^2]
    structure_second_moments_m2: []

    # paper: the paper's law solved exactly over each period; fixed_gain: the share update with
    # share_gain per period; margin: the paper's law with the followers' loop gain capped at
    # loop_gain (the same as paper for N <= 1 / (1 - loop_gain))
    # One of: paper, fixed_gain, margin.
    law: paper

    # [ADVANCED] law fixed_gain: g, the fraction of the way to S/N per period (1 = deadbeat
    # agreement between followers)
    # Range [1e-06, 1].
    share_gain: 1.0

    # law margin: L*, the followers' loop gain at most; the team is stable while the followers'
    # model is below 1 / L* x the truth, and they carry L* x (model / truth) of the thrust
    # Range [0.01, 0.999].
    loop_gain: 0.8

    # the structure model a follower believes: paper_corrected (the paper's scaling laws, yaw row
    # corrected for the moment of the followers' answers to a rotation), paper_verbatim (the paper's
    # law as written: unstable team yaw), modules (N x the module model: exact with a composite
    # plant)
    # One of: paper_corrected, paper_verbatim, modules.
    model: paper_corrected

    # [ADVANCED] alpha: the followers' model is alpha x model (sensitivity studies; the law diverges
    # for alpha >= N/(N-1))
    # Range [0.01, 100].
    model_scale: 1.0

    # none: the model as given; manoeuvre: the whole team first applies a known wrench (a doublet
    # per axis, roboat_model.identification) and every robot fits its model's scale per axis from
    # its own motion; the mission starts after it (lockstep)
    # One of: none, manoeuvre.
    identification: none

    # none: the communication-free law; oracle: apply the leader's wrench from
    # /baseline/leader_wrench; passive: apply nothing (experiment baselines outside the
    # communication-free system)
    # One of: none, oracle, passive.
    baseline: none

    # [ADVANCED] what to keep when the wrench is out of reach
    # One of: scale, torque, force.
    allocation_priority: scale

    # an estimate older than this (node clock) is stale
    # [s] Range [0.001, inf].
    estimate_timeout_s: 0.5

    # time constant of the decay to zero on a NaN or stale estimate
    # [s] Range [0.001, inf].
    decay_time_s: 0.5

    # [ADVANCED] baseline oracle: wall-clock wait for the leader's wrench of a stamp before
    # commanding with the newest one received (if younger than estimate_timeout_s, else decaying)
    # [s] Range [0, inf].
    oracle_grace_s: 0.5
