"""Stamp-ordered fusion of one robot's IMU and odometry, published at the control period boundaries.

The publishing rule (docs/interfaces.md, "The clock and the control cycle"), with T the control
period in integer nanoseconds and boundaries t_k = k T:

1. Measurements are buffered as they arrive.
2. Boundary t_k is closed once every LIVE sensor has delivered a sample stamped >= t_k. A sensor is
   live unless its newest stamp is older than (the newest stamp of any sensor) - its timeout; a
   sensor not heard from yet counts from the first stamp of any sensor. This is stamp time only,
   so lockstep runs are reproducible whatever the machine's load. In realtime (a finite grace) a
   sensor whose next sample is due after t_k has nothing more for it and is not waited for: due is
   its newest stamp plus PHASE_MARGIN of its shortest recent interval; once no live sensor has a
   sample due by t_k, t_k closes, before any sample past it. A real LiDAR is not in phase with the
   control grid, and waiting for samples past t_k held every estimate back by up to a LiDAR
   period. Lockstep samples lie on the grid, where the rule changes nothing.
3. Closing t_k fuses every buffered measurement stamped <= t_k in stamp order (equal stamps:
   odometry before IMU, then arrival order), predicts to t_k and yields an estimate stamped t_k.
4. A wall-clock grace (``sync_grace_s``) bounds the wait when a sample of a live sensor is lost:
   the boundary is then closed without it (counted as a late publish). When the sensors run far
   ahead (by more than max(history_s, 5 T): a stalled realtime process), the boundaries in between
   are skipped (counted) and the newest one is closed; their measurements are still fused.
5. A measurement stamped at or before the last closed boundary (it came after its boundary closed)
   is inserted into the stored history of the last ``history_s`` and the intervals from it on are
   re-fused (robot_localization's approach); older ones are rejected (counted).
6. The filter initialises from the first odometry fix; with no odometry pose fused for
   ``reinit_after_s`` (a dropout, or a jump that the gate keeps rejecting) the next valid fix
   re-initialises it. Before the first fix nothing is published.

7. A sensor back from a timeout (its sample follows its previous one by more than its timeout):
   that sample, if stamped in the interval of the boundary being formed, is fused by
   re-processing right after that boundary closes, not in it. In lockstep it may arrive before or
   after the other sensor's sample of the same period; without this rule the boundary's estimate
   would depend on that order. From its next sample on, the sensor is waited for again.

Wall-clock time enters only through ``wall_now_s`` for rule 4; every value computed depends on the
stamps alone whenever no sample is lost.
"""

from __future__ import annotations

import bisect
import math
from collections import Counter, deque
from dataclasses import dataclass, field

import numpy as np

from roboat_estimation.ekf_config import EkfConfig
from roboat_estimation.ekf_core import FUSED, GATED, NUMERICAL, EkfSnapshot, PlanarEkf
from roboat_estimation.measurements import ODOMETRY, SENSORS, Measurement

INIT = "init"  # the block initialised the filter
BEFORE_INIT = "before_init"  # dropped: nothing to fuse into yet (not a rejection)
REJECTED_OUTCOMES = (GATED, NUMERICAL)
_RATE_WINDOW_NS = 2_000_000_000
PHASE_MARGIN = 0.75  # of a sensor's interval: a sample up to a quarter early is still waited for
_INTERVALS_KEPT = 5


@dataclass(frozen=True)
class Estimate:
    stamp_ns: int
    x: np.ndarray  # process_model state
    P: np.ndarray


@dataclass
class _Book:
    """What, besides the filter itself, a replay has to restore."""

    last_pose_fix_ns: int | None = None
    last_fused_ns: dict[str, int] = field(default_factory=dict)
    reinitialisations: int = 0

    def copy(self) -> "_Book":
        return _Book(self.last_pose_fix_ns, dict(self.last_fused_ns), self.reinitialisations)


@dataclass
class _State:
    ekf: EkfSnapshot | None
    book: _Book


@dataclass
class _Interval:
    start_ns: int  # exclusive
    end_ns: int  # the boundary, inclusive
    before: _State
    measurements: list[Measurement]


@dataclass
class SensorStats:
    received: int = 0
    invalid: int = 0
    duplicate: int = 0
    too_old: int = 0
    reprocessed: int = 0  # late measurements fused by re-processing the history
    outcomes: Counter = field(default_factory=Counter)  # (block kind, outcome) -> count
    last_mahalanobis: dict[str, float] = field(default_factory=dict)
    stamps: deque = field(default_factory=deque)
    stamp_set: set = field(default_factory=set)

    @property
    def rejected(self) -> int:
        gated = sum(n for (_, outcome), n in self.outcomes.items() if outcome in REJECTED_OUTCOMES)
        return self.invalid + self.duplicate + self.too_old + gated

    def rate_hz(self) -> float:
        span_ns = max(self.stamps) - min(self.stamps) if self.stamps else 0
        if span_ns <= 0:
            return 0.0
        return (len(self.stamps) - 1) / (span_ns * 1e-9)


@dataclass
class FilterStats:
    published: int = 0
    late_publishes: int = 0  # boundaries closed by the grace, without a live sensor's sample
    late_publishes_by_sensor: Counter = field(default_factory=Counter)
    skipped_boundaries: int = 0  # not published because the sensors ran far ahead (realtime stall)
    numerical_resets: int = 0


class EkfFusion:
    def __init__(self, config: EkfConfig, grace_s: float | None = None) -> None:
        """``grace_s``: rule 4's bound (default ``config.sync_grace_s``); ``math.inf`` waits for
        every live sensor however long it takes (lockstep: the plant's timeout bounds the wait)."""
        self.config = config
        self.grace_s = config.sync_grace_s if grace_s is None else grace_s
        self.period_ns = config.period_ns
        self.history_ns = int(round(config.history_s * 1e9))
        self.reinit_ns = int(round(config.reinit_after_s * 1e9))
        self._catchup_ns = max(self.history_ns, 5 * self.period_ns)
        self._stamp_window_ns = max(_RATE_WINDOW_NS, self.history_ns + self.period_ns)
        self.ekf = PlanarEkf(config.jerk_psd_linear, config.jerk_psd_yaw)
        self.book = _Book()
        self.sensors = {s: SensorStats() for s in SENSORS}
        self.stats = FilterStats()
        self.last_estimate: Estimate | None = None
        self._buffer: list[Measurement] = []
        self._newest_ns: dict[str, int] = {}
        self._intervals_ns: dict[str, deque[int]] = {s: deque(maxlen=_INTERVALS_KEPT) for s in SENSORS}
        self._in_phase_only = not math.isfinite(self.grace_s)  # lockstep: rule 2 without its realtime clause
        self._first_ns: int | None = None
        self._next_boundary_ns: int | None = None
        self._last_boundary_ns: int | None = None
        self._history: deque[_Interval] = deque()
        self._pending_since_s: float | None = None
        self._returning: list[Measurement] = []
        self._seq = 0
        self._events: deque[tuple[str, str]] = deque(maxlen=1000)  # drained by the node

    # ---- input -------------------------------------------------------------------------------
    def reject(self, sensor: str, reason: str) -> None:
        """Count a message that could not be turned into a measurement (invalid values)."""
        self.sensors[sensor].invalid += 1
        self._events.append((sensor, reason))

    def add(self, m: Measurement, wall_now_s: float) -> list[Estimate]:
        """Take one measurement; returns the estimates of the boundaries it completed."""
        stats = self.sensors[m.sensor]
        if m.stamp_ns in stats.stamp_set:
            stats.duplicate += 1
            self._events.append((m.sensor, f"duplicate stamp {m.stamp_ns * 1e-9:.9f} s"))
            return self.poll(wall_now_s)
        self._seq += 1
        m.seq = self._seq
        stats.received += 1
        if self._first_ns is None:
            self._first_ns = m.stamp_ns
        previous = self._newest_ns.get(m.sensor)
        self._remember_stamp(stats, m.stamp_ns, max(previous if previous is not None else m.stamp_ns, m.stamp_ns))
        if self._is_returning(m, previous):
            self._returning.append(m)  # rule 7
            return self.poll(wall_now_s)
        if previous is not None and m.stamp_ns > previous:
            self._intervals_ns[m.sensor].append(m.stamp_ns - previous)
        self._newest_ns[m.sensor] = max(self._newest_ns.get(m.sensor, m.stamp_ns), m.stamp_ns)
        if self._last_boundary_ns is not None and m.stamp_ns <= self._last_boundary_ns:
            self._add_late(m)
        else:
            self._buffer.append(m)
        return self.poll(wall_now_s)

    def poll(self, wall_now_s: float) -> list[Estimate]:
        """Close every boundary that is ready (rule 2) or whose grace has expired (rule 4)."""
        out: list[Estimate] = []
        while self._newest_ns:
            if self._next_boundary_ns is None:
                self._next_boundary_ns = -(-self._first_ns // self.period_ns) * self.period_ns
            t_k = self._next_boundary_ns
            newest_any = max(self._newest_ns.values())
            if newest_any < t_k and not self._nothing_more_due(t_k, newest_any):
                self._pending_since_s = None
                break
            if newest_any - t_k > self._catchup_ns:
                # Far behind (a stall in realtime): jump to the newest boundary instead of
                # publishing a burst of stale estimates; the skipped measurements are still fused.
                newest_boundary = newest_any // self.period_ns * self.period_ns
                self.stats.skipped_boundaries += (newest_boundary - t_k) // self.period_ns
                t_k = self._next_boundary_ns = newest_boundary
            missing = [s for s in SENSORS if self._is_live(s, newest_any) and not self._reached(s, t_k)]
            if missing:
                if self._pending_since_s is None:
                    self._pending_since_s = wall_now_s
                if wall_now_s - self._pending_since_s < self.grace_s:
                    break
                self.stats.late_publishes += 1
                self.stats.late_publishes_by_sensor.update(missing)
            self._pending_since_s = None
            estimate = self._close(t_k)
            if estimate is not None:
                out.append(estimate)
            self._next_boundary_ns = t_k + self.period_ns
            self._release_returning()
        return out

    def _is_returning(self, m: Measurement, previous_ns: int | None) -> bool:
        """The first sample after a gap longer than the sensor's timeout (a property of the sensor's
        own, ordered stream), stamped in the interval of the boundary not yet closed."""
        if previous_ns is None or m.stamp_ns - previous_ns <= self.config.timeout_ns(m.sensor):
            return False
        if self._last_boundary_ns is None or m.stamp_ns <= self._last_boundary_ns:
            return False  # before the first boundary, or late anyway
        return self._next_boundary_ns is not None and m.stamp_ns <= self._next_boundary_ns

    def _release_returning(self) -> None:
        returning, self._returning = self._returning, []
        for m in returning:
            self._newest_ns[m.sensor] = max(self._newest_ns.get(m.sensor, m.stamp_ns), m.stamp_ns)
            self._add_late(m)

    def drain_events(self) -> list[tuple[str, str]]:
        """(sensor, reason) of every rejection since the last call (the node logs them, throttled)."""
        events = list(self._events)
        self._events.clear()
        return events

    # ---- liveness ----------------------------------------------------------------------------
    def _reached(self, sensor: str, t_ns: int) -> bool:
        """Rule 2: the sensor has delivered everything stamped up to ``t_ns``."""
        newest = self._newest_ns.get(sensor)
        if newest is None:
            return False
        if newest >= t_ns:
            return True
        intervals = self._intervals_ns[sensor]
        if self._in_phase_only or len(intervals) < _INTERVALS_KEPT:
            return False
        return newest + PHASE_MARGIN * min(intervals) > t_ns  # realtime: its next sample is due after t_ns

    def _nothing_more_due(self, t_k: int, newest_any: int) -> bool:
        """Realtime: no live sensor has a sample due at or before ``t_k`` (rule 2's clause), so
        the estimate of t_k can go out before any sample past it (samples just before the grid)."""
        if self._in_phase_only:
            return False
        return all(self._reached(s, t_k) for s in SENSORS if self._is_live(s, newest_any))

    def _is_live(self, sensor: str, newest_any: int) -> bool:
        # A sensor not heard from yet is waited for as if its last sample came at the first stamp.
        newest = self._newest_ns.get(sensor, self._first_ns)
        return newest >= newest_any - self.config.timeout_ns(sensor)

    # ---- fusion ------------------------------------------------------------------------------
    def _close(self, t_k: int) -> Estimate | None:
        batch = sorted((m for m in self._buffer if m.stamp_ns <= t_k), key=Measurement.sort_key)
        self._buffer = [m for m in self._buffer if m.stamp_ns > t_k]
        start = self._last_boundary_ns if self._last_boundary_ns is not None else -1
        self._history.append(_Interval(start, t_k, self._state(), batch))
        self._run_interval(batch, t_k)
        self._last_boundary_ns = t_k
        while self._history and self._history[0].end_ns < t_k - self.history_ns:
            self._history.popleft()
        return self._estimate(t_k)

    def _run_interval(self, batch: list[Measurement], t_k: int) -> None:
        for m in batch:
            self._fuse(m)
            self._count(m, +1)
        if self.ekf.initialised and not self.ekf.predict_to(t_k):
            self._numerical_reset("prediction to the boundary was not finite")

    def _fuse(self, m: Measurement) -> None:
        if m.sensor == ODOMETRY and self._needs_init(m.stamp_ns):
            self._initialise(m)
            m.outcomes = [INIT] * len(m.blocks)
            return
        if not self.ekf.initialised:
            m.outcomes = [BEFORE_INIT] * len(m.blocks)
            return
        if not self.ekf.predict_to(m.stamp_ns):
            self._numerical_reset("prediction was not finite")
            m.outcomes = [NUMERICAL] * len(m.blocks)
            return
        outcomes = []
        stats = self.sensors[m.sensor]
        for block in m.blocks:
            result = self.ekf.update(block, self.config.gate(block.kind))
            outcomes.append(result.outcome)
            stats.last_mahalanobis[block.kind] = result.mahalanobis
            if result.outcome == FUSED:
                self.book.last_fused_ns[m.sensor] = m.stamp_ns
                if block.kind == "odom_pose":
                    self.book.last_pose_fix_ns = m.stamp_ns
        m.outcomes = outcomes

    def _needs_init(self, t_ns: int) -> bool:
        if not self.ekf.initialised or self.book.last_pose_fix_ns is None:
            return True
        return t_ns - self.book.last_pose_fix_ns > self.reinit_ns

    def _initialise(self, m: Measurement) -> None:
        cfg = self.config
        pose = m.blocks[0]
        x0 = np.zeros(9)
        var = np.zeros(9)
        x0[0:3] = pose.z
        P0 = np.zeros((9, 9))
        P0[0:3, 0:3] = pose.cov
        twist = next((b for b in m.blocks if b.kind == "odom_twist"), None)
        if twist is not None:
            x0[3:6] = twist.z
            P0[3:6, 3:6] = twist.cov
        else:
            var[3:6] = [cfg.init_velocity_std_mps**2] * 2 + [cfg.init_yaw_rate_std_radps**2]
        var[6:9] = [cfg.init_accel_std_mps2**2] * 2 + [cfg.init_yaw_accel_std_radps2**2]
        P0 += np.diag(var)
        if self.ekf.initialised:
            self.book.reinitialisations += 1
        self.ekf.initialise(m.stamp_ns, x0, P0)
        self.book.last_pose_fix_ns = m.stamp_ns
        self.book.last_fused_ns[ODOMETRY] = m.stamp_ns

    def _numerical_reset(self, reason: str) -> None:
        """Never publish a non-finite estimate: forget the state, wait for the next odometry fix."""
        self.ekf.reset()
        self.book.last_pose_fix_ns = None
        self.stats.numerical_resets += 1
        self._events.append(("filter", f"{reason}; waiting for the next odometry fix"))

    def _estimate(self, t_k: int) -> Estimate | None:
        if not self.ekf.initialised:
            return None
        self.ekf.ensure_positive_definite()
        x, P = self.ekf.x, self.ekf.P
        if not math.isfinite(float(x.sum()) + float(P.sum())):  # one reduction: inf - inf is nan
            self._numerical_reset("estimate was not finite")
            return None
        self.last_estimate = Estimate(t_k, x, P)
        self.stats.published += 1
        return self.last_estimate

    # ---- late measurements -------------------------------------------------------------------
    def _add_late(self, m: Measurement) -> None:
        history = self._history
        if not history or m.stamp_ns <= history[0].start_ns:
            self.sensors[m.sensor].too_old += 1
            self._events.append((m.sensor, f"stamp {m.stamp_ns * 1e-9:.3f} s is older than the history "
                                 f"({self.config.history_s:g} s before {self._last_boundary_ns * 1e-9:.3f} s)"))
            return
        ends = [iv.end_ns for iv in history]
        first = bisect.bisect_left(ends, m.stamp_ns)
        history[first].measurements.append(m)
        history[first].measurements.sort(key=Measurement.sort_key)
        self.sensors[m.sensor].reprocessed += 1
        self._restore(history[first].before)
        for k in range(first, len(history)):
            interval = history[k]
            interval.before = self._state()
            for other in interval.measurements:
                if other.outcomes:
                    self._count(other, -1)
            self._run_interval(interval.measurements, interval.end_ns)

    def _state(self) -> _State:
        return _State(self.ekf.snapshot(), self.book.copy())

    def _restore(self, state: _State) -> None:
        self.ekf.restore(state.ekf)
        self.book = state.book.copy()

    def _count(self, m: Measurement, sign: int) -> None:
        counts = self.sensors[m.sensor].outcomes
        for block, outcome in zip(m.blocks, m.outcomes):
            counts[(block.kind, outcome)] += sign

    def _remember_stamp(self, stats: SensorStats, stamp_ns: int, newest: int) -> None:
        stats.stamps.append(stamp_ns)
        stats.stamp_set.add(stamp_ns)
        while stats.stamps and stats.stamps[0] < newest - self._stamp_window_ns:
            stats.stamp_set.discard(stats.stamps.popleft())

    # ---- introspection -----------------------------------------------------------------------
    @property
    def initialised(self) -> bool:
        return self.ekf.initialised

    @property
    def reinitialisations(self) -> int:
        return self.book.reinitialisations

    @property
    def waiting(self) -> bool:
        """A boundary waits for a live sensor: the caller must poll again once the grace may expire."""
        return self._pending_since_s is not None

    @property
    def buffered(self) -> int:
        return len(self._buffer)

    def last_fused_ns(self, sensor: str) -> int | None:
        return self.book.last_fused_ns.get(sensor)

