"""The moment correction (roboat_model.structure.moment_corrected_model) makes the team's yaw
stable, where the paper's law verbatim is not - for every layout, with no robot knowing its
position."""

import numpy as np
import pytest

from roboat_follower.closed_loop import Scenario, constant, simulate
from roboat_follower.stability import closed_loop_map, spectral_radius
from roboat_model.layout import parse_layout


@pytest.mark.parametrize("layout", ["parallel3", "series3", "3x3", "canal65"])
def test_verbatim_law_is_yaw_unstable_and_the_corrected_law_is_stable(module, layout):
    lay = parse_layout(layout)
    verbatim = spectral_radius(closed_loop_map(module, lay, moment_correction=False))
    corrected = spectral_radius(closed_loop_map(module, lay, moment_correction=True))
    assert verbatim > 1.0 + 1e-3, verbatim  # a yaw disturbance grows under a constant leader wrench
    assert corrected < 1.0, corrected


def test_corrected_followers_reach_the_leaders_torque_while_the_structure_turns(module):
    """Constant leader wrench with a torque: with the correction the followers' torques settle on
    the leader's (their mean exactly; each within the Coriolis terms of its own local velocity) and
    the structure turns the way the leader pushes. Verbatim, the followers end up pushing against
    the leader and turn the structure the other way."""
    wrench = constant((2.0, 0.5, 1.0))
    lay = parse_layout("series3")
    good = simulate(Scenario(lay, duration_s=30.0, leader_wrench=wrench, moment_correction=True), module)
    followers_torque = good.followers[-1, :, 2]
    assert np.mean(followers_torque) == pytest.approx(1.0, rel=0.01)
    assert np.all(np.abs(followers_torque - 1.0) < 0.1)
    assert good.nu[-1, 2] > 0.05 and np.std(good.nu[-50:, 2]) < 1e-3  # a steady left turn
    bad = simulate(Scenario(lay, duration_s=30.0, leader_wrench=wrench, moment_correction=False), module)
    assert np.all(bad.followers[-1, :, 2] < -1.0)  # against the leader's +1 N m
    assert bad.nu[-1, 2] < -0.05  # turning right
