"""A node's diagnostics timer fires first at the node's phase in its period, then every period:
a team's reports are spread over the period (roboat_runtime.diagnostics.publish_phase_s)."""

from __future__ import annotations

import time

import numpy as np

from roboat_runtime.diagnostics import publish_phase_s
from roboat_runtime.ros.node import ContractNode

PERIOD_S = 0.4


def test_the_diagnostics_timer_fires_at_the_nodes_phase_then_every_period(ros):
    node = ros.add(ContractNode("ekf", namespace="/r7", context=ros.context))
    phase_s = publish_phase_s("/r7/ekf", PERIOD_S)
    assert 0.1 < phase_s < PERIOD_S - 0.05  # this name's phase is far from 0: the test can tell
    fired: list[float] = []
    start = time.monotonic()
    node.create_diagnostics_timer(PERIOD_S, lambda: fired.append(time.monotonic() - start))
    assert ros.spin_until(lambda: len(fired) >= 4, timeout_s=5.0), fired
    times = np.array(fired[:4])
    assert abs(times[0] - phase_s) < 0.08, times  # not at one period, as a plain timer would
    assert np.allclose(np.diff(times), PERIOD_S, atol=0.08), times
