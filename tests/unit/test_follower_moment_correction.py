"""The moment correction (roboat_model.structure.moment_corrected_model) makes the team's yaw
stable, where the paper's law verbatim is not - for every layout, with no robot knowing its
position."""

import numpy as np
import pytest

from roboat_testbed.follower_loop import LoopSetup, constant, simulate
from roboat_follower.stability import closed_loop_map, spectral_radius
from roboat_model.layout import parse_layout


@pytest.mark.parametrize("layout", ["parallel3", "series3", "3x3", "canal65"])
def test_verbatim_law_is_yaw_unstable_and_the_corrected_law_is_stable(module, layout):
    lay = parse_layout(layout)
    verbatim = spectral_radius(closed_loop_map(module, lay, follower_model="paper_verbatim"))
    corrected = spectral_radius(closed_loop_map(module, lay, follower_model="paper_corrected"))
    assert verbatim > 1.0 + 1e-3, verbatim  # a yaw disturbance grows under a constant leader wrench
    assert corrected < 1.0, corrected


def test_corrected_followers_reach_the_leaders_torque_while_the_structure_turns(module):
    """Constant leader wrench with a torque: with the correction the followers' torques settle on
    the leader's (their mean exactly; each within the Coriolis terms of its own local velocity) and
    the structure turns the way the leader pushes. Verbatim, the followers end up pushing against
    the leader and turn the structure the other way."""
    wrench = constant((2.0, 0.5, 1.0))
    lay = parse_layout("series3")
    good = simulate(LoopSetup(lay, duration_s=30.0, leader_wrench=wrench, model="paper_corrected"), module)
    followers_torque = good.followers[-1, :, 2]
    assert np.mean(followers_torque) == pytest.approx(1.0, rel=0.01)
    assert np.all(np.abs(followers_torque - 1.0) < 0.1)
    assert good.nu[-1, 2] > 0.05 and np.std(good.nu[-50:, 2]) < 1e-3  # a steady left turn
    bad = simulate(LoopSetup(lay, duration_s=30.0, leader_wrench=wrench, model="paper_verbatim"), module)
    assert np.all(bad.followers[-1, :, 2] < -1.0)  # against the leader's +1 N m
    assert bad.nu[-1, 2] < -0.05  # turning right


def test_canal65_followers_need_the_layouts_second_moments_to_share_the_torque(module):
    """65 = 8 x 8 + 1 is not the rectangle Assumption 1 describes: its sum rx^2 is 288 m^2, the
    rectangle's 351. The correction subtracts ~97 % of the yaw inertia, so that error leaves the
    followers' yaw model far from the plant's and their steady torque share alpha / (N - alpha (N - 1))
    near zero. Told the layout's two second moments (one pair for the whole structure), they share it."""
    lay = parse_layout("canal65")
    torque = constant((0.0, 0.0, 2.0))
    shares = {}
    for told in (False, True):
        run = simulate(LoopSetup(lay, duration_s=30.0, leader_wrench=torque, model="paper_corrected",
                                layout_moments=told), module)
        shares[told] = float(np.mean(run.followers[-1, :, 2])) / 2.0
    assert shares[False] < 0.05, shares  # measured 0.02
    assert shares[True] > 0.3, shares  # measured 0.41 at 30 s, still rising (0.55 at 120 s)
    assert spectral_radius(closed_loop_map(module, lay, follower_model="paper_corrected", layout_moments=True)) < 1.0
