"""The run's tracking watchdog: ends a run whose structure has left its reference (pure: no rclpy).

A diverged controller (a gain, a model or a noise setting out of its range) can drive the team
tens of metres away and the run would still go on to its end: minutes of a 65-robot run recorded
for nothing. The orchestrator asks this watchdog about every ground-truth pose it sees; the first
pose farther than ``max_position_error_m`` from the reference (or not finite) ends the run as a
failure, with the bag and the report still finalised. ``max_position_error_m = 0`` turns it off.
"""

from __future__ import annotations

import math
from typing import Sequence

from roboat_model.trajectory import Trajectory

DEFAULT_MAX_POSITION_ERROR_M = 5.0  # out of the 12 x 6 m pool, or through a canal bank (3.5 m half width)


class TrackingWatchdog:
    def __init__(self, reference: Trajectory, max_position_error_m: float = DEFAULT_MAX_POSITION_ERROR_M,
                 start_s: float = 0.0) -> None:
        self.reference = reference
        self.start_s = float(start_s)  # the reference's t = 0 on the run's clock (after a manoeuvre)
        self.max_position_error_m = float(max_position_error_m)
        self.last_error_m: float | None = None  # at the last finite pose checked (the progress line shows it)

    @property
    def enabled(self) -> bool:
        return self.max_position_error_m > 0

    def position_error_m(self, t_s: float, eta: Sequence[float]) -> float:
        ref = self.reference.sample(t_s - self.start_s).eta
        return math.hypot(float(eta[0]) - ref[0], float(eta[1]) - ref[1])

    def check(self, t_s: float, eta: Sequence[float]) -> str | None:
        """Why the run must end at this ground-truth pose, or None."""
        if not all(math.isfinite(float(v)) for v in (t_s, *eta[:3])):
            return f"ground truth is not finite at t = {t_s} s: {list(eta[:3])}"
        error = self.last_error_m = self.position_error_m(t_s, eta)
        if self.enabled and error > self.max_position_error_m:
            return (f"the structure is {error:.2f} m from its reference at t = {t_s:.1f} s "
                    f"(more than --max-error {self.max_position_error_m:g} m): run aborted")
        return None
