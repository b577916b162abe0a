"""The run is scored against the reference the leader used: its digest, matched in the bag."""

from __future__ import annotations

import numpy as np

from roboat_bringup.run_data import LEADER_REFERENCE_STATUS, _trajectory, choose_reference, leader_reference
from roboat_model.reference_digest import reference_digest
from roboat_model.trajectory import Trajectory
from roboat_runtime.ros.trajectory_msg import trajectory_to_msg


def circle(radius_m: float, turns: float = 1.5) -> Trajectory:
    t = np.arange(0.0, 60.0, 0.1)
    yaw = 2 * np.pi * turns * t / t[-1]  # unwrapped past pi: the message's quaternion wraps it
    eta = np.column_stack([radius_m * np.sin(yaw), radius_m * (1 - np.cos(yaw)), yaw])
    nu = np.column_stack([np.full_like(t, 0.3), np.zeros_like(t), np.gradient(yaw, t)])
    return Trajectory(t, eta, nu)


def recorded(traj: Trajectory, start_s: float) -> Trajectory:
    """What run_data reads back from the message the leader publishes (yaw as a quaternion, ns)."""
    return _trajectory(trajectory_to_msg(traj, start_s, dt=None))


def test_the_digest_survives_the_message_round_trip_and_tells_references_apart():
    own = circle(2.0)
    for start in (0.0, 12.3, 1234.5678):
        back = recorded(own, start)
        assert reference_digest(back) == reference_digest(own, start)
    assert reference_digest(recorded(own, 12.3)) != reference_digest(own, 12.4), "another start"
    assert reference_digest(circle(2.0 + 1e-5)) != reference_digest(own), "ten micrometres apart"


def test_a_foreign_reference_in_the_bag_is_not_the_one_scored():
    own, foreign = circle(2.0), circle(50.0)
    digest = reference_digest(own, 5.0)
    diagnostics = [(1.0, LEADER_REFERENCE_STATUS, {"digest": "", "start_s": "nan"}),
                   (2.0, LEADER_REFERENCE_STATUS, {"digest": digest, "start_s": "5"}),
                   (3.0, "/sim/plant: clock", {"digest": "feedfacefeedface"})]
    assert leader_reference(diagnostics) == (digest, 5.0)
    bag = [recorded(own, 5.0), recorded(foreign, 5.0)]  # the foreign one published last
    chosen, note = choose_reference(bag, digest, 5.0, None)
    assert chosen is bag[0] and "digest" in note
    # not in the bag: reference.csv (its times from 0) if it has the leader's digest
    chosen, note = choose_reference([bag[1]], digest, 5.0, own)
    assert chosen is not None and chosen.t[0] == 5.0 and "reference.csv" in note
    chosen, note = choose_reference([bag[1]], digest, 5.0, foreign)
    assert chosen is None and "no tracking" in note
    assert choose_reference(bag, "", 0.0, own)[0] is None, "the leader had no reference"
    # a bag from before the leader reported digests: its last recorded reference, as before
    assert choose_reference(bag, None, 0.0, own)[0] is bag[1]
    assert leader_reference([]) == (None, 0.0)
