"""The faults the plant itself injects (``run --fault thruster:...`` and ``dropout:...``), pure.

  thruster  ``ROBOT:NAME@T``        robot ROBOT's thruster NAME (contract.THRUSTER_NAMES) produces
                                    no force from the first control period starting at or after T
  dropout   ``ROBOT:SENSOR@T1-T2``  the plant publishes none of robot ROBOT's SENSOR (imu | odom)
                                    samples stamped in [T1, T2)

ROBOT is the robot's index (1 = r1, the leader); times are the run's simulated seconds from the
plant's start. The plant's parameters ``fault_thrusters`` and ``fault_dropouts`` carry these
strings; ``roboat_bringup.faults`` parses the command line's ``--fault`` with the same functions,
so there is one grammar. :class:`PlantFaults` answers the core (which thrusters are off in a
period) and the node (whether a sample is dropped), and says when each fault begins or ends, so
the node can record it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roboat_runtime.command_faults import FaultSpecError, parse_robot, parse_time, parse_window, split_at
from roboat_runtime.contract import THRUSTER_NAMES

NS_PER_S = 1_000_000_000
SENSORS = ("imu", "odom")


@dataclass(frozen=True)
class ThrusterFault:
    robot: int  # 1-based
    thruster: str  # one of THRUSTER_NAMES
    t_s: float

    @property
    def spec(self) -> str:
        return f"thruster:{self.robot}:{self.thruster}@{self.t_s:g}"


@dataclass(frozen=True)
class SensorDropout:
    robot: int  # 1-based
    sensor: str  # "imu" | "odom"
    t0_s: float
    t1_s: float  # exclusive

    @property
    def spec(self) -> str:
        return f"dropout:{self.robot}:{self.sensor}@{self.t0_s:g}-{self.t1_s:g}"


def parse_thruster_fault(rest: str) -> ThrusterFault:
    """``ROBOT:NAME@T`` (FaultSpecError if malformed)."""
    parts, when = split_at(rest, "ROBOT:NAME@T")
    if len(parts) != 2:
        raise FaultSpecError(f"expected ROBOT:NAME@T, got {rest!r}")
    if parts[1] not in THRUSTER_NAMES:
        raise FaultSpecError(f"unknown thruster {parts[1]!r} (thrusters: {', '.join(THRUSTER_NAMES)})")
    return ThrusterFault(parse_robot(parts[0]), parts[1], parse_time(when))


def parse_dropout(rest: str) -> SensorDropout:
    """``ROBOT:SENSOR@T1-T2`` (FaultSpecError if malformed)."""
    parts, when = split_at(rest, "ROBOT:imu|odom@T1-T2")
    if len(parts) != 2:
        raise FaultSpecError(f"expected ROBOT:imu|odom@T1-T2, got {rest!r}")
    if parts[1] not in SENSORS:
        raise FaultSpecError(f"unknown sensor {parts[1]!r} (sensors: {', '.join(SENSORS)})")
    t0, t1 = parse_window(when)
    return SensorDropout(parse_robot(parts[0]), parts[1], t0, t1)


@dataclass(frozen=True)
class FaultEvent:
    """A plant-side fault beginning or ending at simulated time ``t_s``."""

    spec: str
    kind: str  # "thruster" | "dropout"
    robot: int
    what: str
    t_s: float


class PlantFaults:
    """The plant's faults for a team of ``robots``; times relative to the plant's start."""

    def __init__(self, robots: int, thrusters: tuple[ThrusterFault, ...] = (),
                 dropouts: tuple[SensorDropout, ...] = ()) -> None:
        self.robots = robots
        self.thrusters = thrusters
        self.dropouts = dropouts
        self._thruster_on = [False] * len(thrusters)
        self._dropout_state = [0] * len(dropouts)  # 0 before, 1 inside, 2 after its window
        self.dropped = {d.spec: 0 for d in dropouts}  # samples not published, per dropout

    @property
    def any(self) -> bool:
        return bool(self.thrusters or self.dropouts)

    def thrust_mask(self, t_s: float) -> np.ndarray | None:
        """(robots, 4) of 1.0 and 0.0: the thrusters that produce force in the period starting at
        ``t_s`` (None when every thruster works, the core's fast path)."""
        failed = [f for f in self.thrusters if t_s >= f.t_s - 1e-9]
        if not failed:
            return None
        mask = np.ones((self.robots, len(THRUSTER_NAMES)))
        for f in failed:
            mask[f.robot - 1, THRUSTER_NAMES.index(f.thruster)] = 0.0
        return mask

    def drops(self, robot: int, sensor: str, t_ns: int, start_ns: int = 0) -> bool:
        """Robot ``robot`` (0-based)'s ``sensor`` sample stamped ``t_ns`` is not published."""
        t_s = (t_ns - start_ns) / NS_PER_S
        for d in self.dropouts:
            if d.robot == robot + 1 and d.sensor == sensor and d.t0_s - 1e-9 <= t_s < d.t1_s - 1e-9:
                self.dropped[d.spec] += 1
                return True
        return False

    def events(self, t_s: float) -> list[FaultEvent]:
        """What began or ended by simulated time ``t_s`` (each once), for the record."""
        out = []
        for i, f in enumerate(self.thrusters):
            if not self._thruster_on[i] and t_s >= f.t_s - 1e-9:
                self._thruster_on[i] = True
                out.append(FaultEvent(f.spec, "thruster", f.robot, f"thruster {f.thruster} produces no force", t_s))
        for i, d in enumerate(self.dropouts):
            if self._dropout_state[i] == 0 and t_s >= d.t0_s - 1e-9:
                self._dropout_state[i] = 1
                out.append(FaultEvent(d.spec, "dropout", d.robot, f"{d.sensor} samples withheld", t_s))
            if self._dropout_state[i] == 1 and t_s >= d.t1_s - 1e-9:
                self._dropout_state[i] = 2
                out.append(FaultEvent(d.spec, "dropout", d.robot,
                                      f"{d.sensor} samples published again ({self.dropped[d.spec]} withheld)", t_s))
        return out
