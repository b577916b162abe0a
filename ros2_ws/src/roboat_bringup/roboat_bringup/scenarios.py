"""The scenarios ``./scripts/roboat run --scenario NAME`` knows.

* ``parallel3``, ``series3`` - the paper's experiments: three modules side by side / in tandem in a
  12 x 6 m arena of a swimming pool; steady translations forward, sideways and astern, and a
  rotation segment (a turn while translating). The pool's walls are the arena's edges (origin at
  a corner). Their leader weighs position less than the paper's canal simulation does
  (``POOL_LEADER_WEIGHTS``).
* ``canal65`` - the paper's simulation: 64 followers in an 8 x 8 array with the leader attached at
  the front, through a narrow canal with a bend that forces the structure to rotate; position,
  heading and velocity all tracked; the canal's walls are data (two polylines). Its followers run
  the paper's law with model_scale 0.9 (why: at the scenario).
* ``basin`` - open water for teams of any size (``--layout squareN``; by default canal65's team):
  canal65's parameters on a 30 m straight in a 50 x 20 m basin, whose first 20 s are canal65's
  (the hold, the 10 s ramp to 0.4 m/s). A team too wide for the 7 m canal, or one that swings
  more in heading (the 129 robots of ``./scripts/roboat bench --only scaling``), keeps metres from
  its walls.

Every reference describes the structure's centre of mass (the leader of the 3-module presets sits
there; for canal65 the leader refers its estimate to the centre with its known offset).
``--trajectory FILE`` replaces a scenario's reference with the user's (:func:`with_trajectory`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any, Callable

import numpy as np

from roboat_bringup.set_syntax import set_value_text
from roboat_model.errors import ConfigError
from roboat_model.trajectory import Trajectory, TrajectoryBuilder

Polyline = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    layout: str
    duration_s: float
    trajectory: Callable[[], Trajectory]
    walls: tuple[Polyline, ...] = ()
    # per node type parameter values the scenario needs (e.g. lower sensor rates for 65 robots)
    params: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def start_pose(self) -> list[float]:
        return [float(v) for v in self.trajectory().eta[0]]

    @property
    def sets(self) -> tuple[str, ...]:
        """The scenario's parameters as ``--set`` entries (what ``roboat scenarios`` lists)."""
        return tuple(f"{kind}.{key}={set_value_text(value)}" for kind, values in self.params.items()
                     for key, value in values.items())


POOL = ((0.0, 0.0), (12.0, 0.0), (12.0, 6.0), (0.0, 6.0), (0.0, 0.0))

# The pool's NMPC weights Q_m = Q_Nm on (x, y, psi, u, v, r). The paper gives its weights for the
# canal simulation only (the leader's defaults). A lower position weight makes the leader correct
# the noise's drift at a pace the followers' law keeps up with, so they agree better, at some
# tracking's price; the heading weight is for series3's heading (docs/design.md, the sweep in
# docs/results.md), the yaw rate's damps the series structure's yaw on a plant lighter than the
# model (results.md, "the yaw-rate weight").
POOL_LEADER_WEIGHTS: dict[str, Any] = {"q_m_diag": [3.0, 3.0, 30.0, 10.0, 10.0, 80.0],
                                       "q_nm_diag": [3.0, 3.0, 30.0, 10.0, 10.0, 80.0]}

# The pool scenarios' team first measures how far its model is from the boats (the identification
# manoeuvre, lockstep runs; docs/design.md, "Followers robust to model error"): a plant 20 %
# heavier or lighter than the model is then tracked as well as the nominal one.
IDENTIFY: dict[str, Any] = {"identification": "manoeuvre"}


@lru_cache(maxsize=None)
def pool_trajectory() -> Trajectory:
    """About 70 s in the 12 x 6 m pool, like the paper's experiments: three translations at a steady
    0.4 m/s (each ramped up and down over 3 s) and a rotation segment.

    1. along the pool, forward, then a left turn of radius 2.5 m (the rotation segment: a quarter
       turn while translating, 0.16 rad/s), ending heading across the pool;
    2. sideways back along the pool (the modules are holonomic);
    3. astern, across the pool.

    The legs are steady on purpose: at constant velocity the followers' law converges and its
    agreement with the leader can be read; ramps and the turn show its lag and the local
    measurements' omega x r (metrics.json has the consensus error per phase). Except the third:
    the pool's width leaves it 2 s at speed, less than the law's 3.4 s (5 %) at N = 3, so the
    followers are still catching up when it ends (series3, 2.7 m long, crosses the pool lengthwise
    there). Other references (holds between the legs, a diagonal third leg, a loop) and what they
    gave: docs/design.md, "Tried and not kept"."""
    return (
        TrajectoryBuilder((2.0, 1.2, 0.0))
        .hold(2.0)
        .path((("line", 6.2, 0.0), ("arc", 2.5, math.pi / 2), ("line", 0.3, 0.0)), speed=0.4, ramp_s=3.0)
        .path((("line", 8.0, 0.0),), speed=0.4, ramp_s=3.0, heading_offset=-math.pi / 2)
        .path((("line", 2.0, 0.0),), speed=0.4, ramp_s=3.0, heading_offset=math.pi)
        .hold(3.0)
        .build()
    )


CANAL_HALF_WIDTH_M = 3.5
CANAL_PIECES = (("line", 20.0, 0.0), ("arc", 12.0, math.pi / 2), ("line", 20.0, 0.0))


@lru_cache(maxsize=None)
def canal_trajectory() -> Trajectory:
    return (
        TrajectoryBuilder((6.0, 0.0, 0.0))
        .hold(3.0)
        .path(CANAL_PIECES, speed=0.4, ramp_s=10.0)
        .hold(5.0)
        .build()
    )


@lru_cache(maxsize=None)
def canal_walls() -> tuple[Polyline, Polyline]:
    """The canal's banks: the centreline (extended 8 m before and after) offset by +-half width."""
    centre = TrajectoryBuilder((-2.0, 0.0, 0.0), dt=0.05).path(
        (("line", 28.0, 0.0), ("arc", 12.0, math.pi / 2), ("line", 28.0, 0.0)), speed=1.0, ramp_s=1.0
    ).build()
    xy, psi = centre.eta[:, :2], centre.eta[:, 2]
    normal = np.column_stack([-np.sin(psi), np.cos(psi)])
    keep = slice(None, None, 10)
    left = xy + CANAL_HALF_WIDTH_M * normal
    right = xy - CANAL_HALF_WIDTH_M * normal
    as_tuple = lambda pts: tuple((round(float(x), 4), round(float(y), 4)) for x, y in pts[keep])  # noqa: E731
    return as_tuple(left), as_tuple(right)


BASIN = ((0.0, 0.0), (50.0, 0.0), (50.0, 20.0), (0.0, 20.0), (0.0, 0.0))


@lru_cache(maxsize=None)
def basin_trajectory() -> Trajectory:
    """canal65's start (a 3 s hold, the 10 s ramp to 0.4 m/s), then straight on: 30 m along the
    basin's middle, from x = 10 m to 40 m (a 12 x 11 structure keeps over 4 m from every wall)."""
    return (
        TrajectoryBuilder((10.0, 10.0, 0.0))
        .hold(3.0)
        .path((("line", 30.0, 0.0),), speed=0.4, ramp_s=10.0)
        .hold(5.0)
        .build()
    )


# What canal65 sets for its 65 robots (why: at the scenario); the basin runs the same.
# 20 Hz IMUs: two cores carry 1 300 IMU messages a second, not 3 250. model_scale 0.9: at
# N = 65 the paper's loop gain 64/65 leaves the structure near neutral (the followers
# supply 64/65 of its inertia, late and noisy) and its heading swings; 0.9 caps it at
# 0.886. No identification manoeuvre here: with it (and the margin law) the heading
# at N = 65 came out 6-21 deg from run to run, touching the wall in two of six
# (docs/results.md, "followers robust to model error").
# The paper's NMPC without the disturbance estimate: the leader's own thrust is 1.5 % of
# the team's, and an estimate of the whole structure's unmodelled force, noisy as the
# structure's velocity estimate times its 1 000 kg, becomes the leader's force chatter
# (docs/results.md, the offset-free leader at N = 65).
LARGE_TEAM_PARAMS: dict[str, dict[str, Any]] = {"plant": {"imu_rate_hz": 20.0},
                                                "follower": {"model_scale": 0.9},
                                                "leader": {"disturbance_model": "none"}}

SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            "parallel3",
            "paper experiment: 3 modules in parallel (l=1, w=3) in the 12 x 6 m pool",
            "parallel3", pool_trajectory().duration_s, pool_trajectory, (POOL,),
            params={"leader": POOL_LEADER_WEIGHTS, "follower": IDENTIFY},
        ),
        Scenario(
            "series3",
            "paper experiment: 3 modules in series (l=3, w=1) in the 12 x 6 m pool",
            "series3", pool_trajectory().duration_s, pool_trajectory, (POOL,),
            params={"leader": POOL_LEADER_WEIGHTS, "follower": IDENTIFY},
        ),
        Scenario(
            "canal65",
            "paper simulation: 8 x 8 followers + the leader at the front through a canal with a 90 deg bend",
            "canal65", canal_trajectory().duration_s, canal_trajectory, canal_walls(),
            params=LARGE_TEAM_PARAMS,  # the parameters of 65 robots, and why: at LARGE_TEAM_PARAMS
        ),
        Scenario(
            "basin",
            "open water for any team (--layout squareN): canal65's team and parameters on a 30 m straight in a "
            "50 x 20 m basin",
            "canal65", basin_trajectory().duration_s, basin_trajectory, (BASIN,), params=LARGE_TEAM_PARAMS,
        ),
    )
}

DEFAULT_SCENARIO = "parallel3"
# the longest run (--duration) and reference (--trajectory): an hour of simulated time, about an
# hour of wall time for a pool team in lockstep and 10 h for canal65's (RTF 0.1)
MAX_DURATION_S = 3600.0


def with_trajectory(scenario: Scenario, trajectory: Trajectory, source: str) -> Scenario:
    """``scenario`` with its reference replaced: the same layout, walls and parameters; the
    duration and the start pose are the trajectory's, which must start at t = 0."""
    if abs(float(trajectory.t[0])) > 1e-9:
        raise ConfigError("trajectory", f"{source}: must start at t = 0 s, starts at {trajectory.t[0]:g} s")
    if float(trajectory.t[-1]) > MAX_DURATION_S:
        raise ConfigError("trajectory", f"{source}: lasts {trajectory.t[-1]:g} s, at most {MAX_DURATION_S:g} s")
    return replace(scenario, description=f"{scenario.description}; reference from {source}",
                   duration_s=float(trajectory.t[-1]), trajectory=lambda: trajectory)


def get_scenario(name: str) -> Scenario:
    if name not in SCENARIOS:
        raise ConfigError("scenario", f"unknown scenario {name!r} (known: {', '.join(SCENARIOS)})")
    return SCENARIOS[name]
