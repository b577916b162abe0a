"""The consensus floor: the consensus errors of an ideal run of the same reference (pure numpy).

An ideal run tracks the reference exactly and every follower measures its own motion exactly, so
what is left of the consensus error is the followers' law itself on that reference: its lag
when the wrench the reference needs changes, and the omega x r_i of local sensing while turning.
The gap between a run's ``consensus_*_rel_error`` and its ``*_floor`` is what the leader, the
estimation and the noise add; the floor is what no leader can remove without another law or
another reference.

Per control period t_k (the run's leader stamps):

1. follower i measures nu_i = H(r_i) nu_r(t_k) and its rate (``roboat_model.kinematics``: the
   reference's body velocity at the follower's offset) and its own controller
   (:class:`~roboat_follower.controller.FollowerController`, the run's follower parameters, its
   allocation and thrust limits included) commands d_i;
2. the leader supplies the rest of the wrench the reference needs,
   tau_r = M_g nu_dot_r + C_g(nu_r) nu_r + D_g nu_r (the run's plant model), so that the wrenches
   sum to tau_r by eq. NForce: H(r_1)^T d_1 = tau_r - sum_i H(r_i)^T d_i. It is not clipped to
   the thrusters' reach: the floor asks what agreement perfect tracking leaves.

The errors are then computed exactly as the run's (``metrics.consensus_errors``), from t >= 10 s.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from roboat_follower.controller import FollowerController
from roboat_follower.follower_config import follower_config
from roboat_leader.feedforward import steady_wrench
from roboat_model.kinematics import local_velocity, local_velocity_rate
from roboat_model.layout import Layout
from roboat_model.params import ModuleParams
from roboat_model.structure import structure_wrench
from roboat_model.trajectory import Trajectory
from roboat_model.vessel import Dof3Model

from roboat_bringup.metrics import CONSENSUS_FROM_S, PHASES, consensus_errors

FLOOR_KEYS = ("consensus_force_rel_error_floor", "consensus_torque_rel_error_floor",
              "consensus_force_rel_error_floor_by_phase")
Wrenches = dict[int, tuple[np.ndarray, np.ndarray]]  # robot -> (t, [X, Y, N] per period), as RunData.wrench


def leader_remainder(tau_r: np.ndarray, leader_offset: np.ndarray, follower_offsets: np.ndarray,
                     follower_wrenches: np.ndarray) -> np.ndarray:
    """d_1 with H(r_1)^T d_1 + sum_i H(r_i)^T d_i = tau_r (eq. NForce solved for the leader)."""
    rest = np.asarray(tau_r, dtype=float) - structure_wrench(follower_offsets, follower_wrenches)
    rx, ry = leader_offset
    return np.array([rest[0], rest[1], rest[2] - (rx * rest[1] - ry * rest[0])])


def ideal_wrenches(ref: Trajectory, times: np.ndarray, layout: Layout, module: ModuleParams,
                   follower_values: Mapping[str, Any], plant_model: Dof3Model) -> Wrenches:
    """robot -> (t, [X, Y, N] per period) of the ideal run (module docstring), in the layout of
    ``RunData.wrench``. ``times`` must increase strictly (the control periods)."""
    times = np.asarray(times, dtype=float)
    offsets = layout.offsets(module)
    # the law itself: no baseline, and the exact model the ideal run gives it (no manoeuvre)
    config = follower_config(dict(follower_values) | {"baseline": "none", "identification": "none"})
    controllers = [FollowerController(config, module) for _ in range(1, layout.robots)]
    _, nu, nu_dot = ref.sample_many(times)
    tau_r = steady_wrench(plant_model, nu, nu_dot)
    out = np.zeros((times.size, layout.robots, 3))
    for k, t in enumerate(times):
        stamp_ns = int(round(t * 1e9))
        for i, ctl in enumerate(controllers, start=1):
            cmd = ctl.command(stamp_ns, local_velocity(nu[k], offsets[i]), local_velocity_rate(nu_dot[k], offsets[i]))
            out[k, i] = cmd.wrench
        out[k, 0] = leader_remainder(tau_r[k], offsets[0], offsets[1:], out[k, 1:])
    return {robot: (times, out[:, robot - 1]) for robot in range(1, layout.robots + 1)}


def ideal_run(ref: Trajectory | None, times: np.ndarray, layout: Layout, module: ModuleParams,
              follower_values: Mapping[str, Any], plant_model: Dof3Model) -> Wrenches | None:
    """:func:`ideal_wrenches`, or None without a reference, followers or periods, or when the
    followers run a baseline instead of the law (the floor is the law's)."""
    times = np.asarray(times, dtype=float)
    if ref is None or layout.robots < 2 or not times.size or follower_values.get("baseline", "none") != "none":
        return None
    return ideal_wrenches(ref, times, layout, module, follower_values, plant_model)


def floor_metrics(ideal: Wrenches | None, ref: Trajectory | None, t_from: float = CONSENSUS_FROM_S) -> dict[str, Any]:
    """The ideal run's ``consensus_errors`` (from ``t_from``) under the floor's names: ``*_floor``
    for the overall medians, ``consensus_force_rel_error_floor_by_phase`` for the force's per phase."""
    errors = consensus_errors(ideal, t_from, ref=ref) if ideal is not None and ref is not None else {}
    return {
        FLOOR_KEYS[0]: errors.get("consensus_force_rel_error"),
        FLOOR_KEYS[1]: errors.get("consensus_torque_rel_error"),
        FLOOR_KEYS[2]: errors.get("consensus_force_rel_error_by_phase", {p: None for p in PHASES}),
    }
