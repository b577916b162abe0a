"""One follower's controller: its own estimate in, a wrench its thrusters can produce out.

Per estimate stamp t_k (integer nanoseconds) the controller returns exactly one :class:`Command`:

* ``law``: the consensus law (``roboat_follower.consensus``) on the robot's own local velocity and
  its rate; the result is allocated to the thrusters (``roboat_model.allocation``) and the law's
  state is set to what the thrusters achieve, B f. The state can therefore never wind up beyond
  the thrust limits, and after saturation the law resumes from the wrench really applied.
* ``decay``: the estimate is NaN/inf or stale: the wrench decays to zero,
  d <- d exp(-dt / decay_time_s). When good estimates return, the law resumes from there.
* ``oracle`` / ``passive``: experiment baselines outside the communication-free system: apply
  the leader's wrench (what a communicating team would reach), or nothing.
* ``identify`` (variant ``identification`` manoeuvre): within the team's identification manoeuvre
  (``roboat_model.identification``) the robot applies the manoeuvre's wrench and collects its
  measured S_i (with its model's rigid-body form: nobody answers a rotation then); when it ends,
  the law measures with its model divided, row by row, by the scale it identified, and starts
  from rest.

The step dt is the difference of consecutive stamps (the nominal period for the first), capped at
estimate_timeout_s so that a long gap can't be integrated as if the estimate had been held.
Outputs are always finite and within the thrust limits. Nothing here reads a clock.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, replace

import numpy as np

from roboat_model.allocation import ThrustAllocator
from roboat_model.params import ModuleParams
from roboat_model.identification import TEAM_MANOEUVRE, IdentifiedScale, Manoeuvre, ScaleEstimator

from roboat_follower.consensus import ConsensusLaw, follower_structure_model, structure_wrench_estimate
from roboat_follower.follower_config import FollowerConfig

MODES = ("law", "decay", "oracle", "passive", "identify")


@dataclass(frozen=True)
class Command:
    stamp_ns: int
    thrusts_n: np.ndarray  # f1..f4 (left, right, anterior, rear) [N]
    wrench: np.ndarray  # B f: the wrench those thrusts produce [N, N, N m]
    saturated: bool  # the requested wrench was out of reach
    mode: str  # one of MODES
    sum_estimate: np.ndarray | None = None  # S_i, law mode only [N, N, N m]
    reason: str = ""  # why the controller decayed


class FollowerController:
    def __init__(self, config: FollowerConfig, module: ModuleParams) -> None:
        self.config = config
        variant = config.variant
        model = follower_structure_model(module, config.dims, variant.model, variant.model_scale)
        self.law = ConsensusLaw(model, config.robots, variant.law, config.period_s, variant.share_gain,
                                variant.loop_gain)
        self.allocator = ThrustAllocator(module, config.allocation_priority)
        self.state = np.zeros(3)  # d_i: the achieved wrench of the last command
        self.last_stamp_ns: int | None = None
        self.counts: Counter[str] = Counter()  # commands per mode, "saturated", decay reasons
        self.last_mode = ""  # mode of the last command
        self.last_reason = ""  # why the last command decayed ("" if it did not)
        # the identification manoeuvre (None: the model as given) and, once it is over, its result
        self.manoeuvre: Manoeuvre | None = None
        self.identified: IdentifiedScale | None = None
        if variant.identifies:
            self.manoeuvre = TEAM_MANOEUVRE
            self._estimator = ScaleEstimator(self.manoeuvre, config.robots, config.period_s)
            # the rigid-body form of the followers' model: what the motion obeys while every robot
            # applies the manoeuvre's wrench (no answers to a rotation to correct for)
            rigid = "modules" if variant.model == "modules" else "paper_verbatim"
            self._rigid_model = follower_structure_model(module, config.dims, rigid, variant.model_scale)

    def command(
        self,
        stamp_ns: int,
        nu_i: np.ndarray | None,
        nu_dot_i: np.ndarray | None,
        stale: bool = False,
        oracle_wrench: np.ndarray | None = None,
    ) -> Command:
        """The command for the period starting at ``stamp_ns`` (must increase from call to call).

        ``nu_i``/``nu_dot_i`` None or non-finite, or ``stale``, make the controller decay.
        ``oracle_wrench`` is the leader's wrench in baseline 'oracle' (None: not received).
        """
        dt = self._advance(stamp_ns)
        reason = self._invalid_reason(nu_i, nu_dot_i, stale)
        if self.manoeuvre is not None and self.identified is None:
            if self.manoeuvre.active(stamp_ns * 1e-9):
                return self._identify(stamp_ns, None if reason else (nu_i, nu_dot_i))
            self._finish_identification()
        if reason:
            return self._decay(stamp_ns, dt, reason)
        if self.config.variant.baseline == "passive":
            return self._apply(stamp_ns, np.zeros(3), "passive")
        if self.config.variant.baseline == "oracle":
            if oracle_wrench is None or not np.isfinite(oracle_wrench).all():
                return self._decay(stamp_ns, dt, "no leader wrench")
            return self._apply(stamp_ns, np.asarray(oracle_wrench, dtype=float), "oracle")
        with np.errstate(over="ignore", invalid="ignore"):
            s_i = self.law.sum_estimate(nu_i, nu_dot_i)
            wanted = self.law.step(self.state, s_i, dt)
        if not np.isfinite(wanted).all():  # finite but absurd inputs can overflow
            return self._decay(stamp_ns, dt, "sum estimate not finite")
        return self._apply(stamp_ns, wanted, "law", s_i)

    def decay(self, stamp_ns: int, reason: str) -> Command:
        """A command without an estimate (the node's stale-estimate watchdog)."""
        return self._decay(stamp_ns, self._advance(stamp_ns), reason)

    # -- internals ----------------------------------------------------------------------------
    def _identify(self, stamp_ns: int, motion: tuple[np.ndarray, np.ndarray] | None) -> Command:
        t_s = stamp_ns * 1e-9
        if motion is not None:
            self._estimator.add(t_s, structure_wrench_estimate(self._rigid_model, *motion))
        return self._apply(stamp_ns, self.manoeuvre.wrench_at(t_s), "identify")

    def _finish_identification(self) -> None:
        """The manoeuvre is over: the law measures with its model over the identified scale, and
        starts from rest (the team does, as at the start of a run)."""
        self.identified = self._estimator.result()
        self.law = replace(self.law, row_scale=tuple(1.0 / self.identified.alpha))
        self.state = np.zeros(3)

    def _advance(self, stamp_ns: int) -> float:
        if self.last_stamp_ns is not None and stamp_ns <= self.last_stamp_ns:
            raise ValueError(f"stamp {stamp_ns} ns is not after the last command's {self.last_stamp_ns} ns")
        if self.last_stamp_ns is None:
            dt = self.config.period_s
        else:
            dt = min((stamp_ns - self.last_stamp_ns) * 1e-9, self.config.estimate_timeout_s)
        self.last_stamp_ns = stamp_ns
        return dt

    @staticmethod
    def _invalid_reason(nu_i: np.ndarray | None, nu_dot_i: np.ndarray | None, stale: bool) -> str:
        if stale:
            return "stale estimate"
        if nu_i is None or nu_dot_i is None:
            return "no estimate"
        if not (np.isfinite(nu_i).all() and np.isfinite(nu_dot_i).all()):
            return "estimate not finite"
        return ""

    def _decay(self, stamp_ns: int, dt: float, reason: str) -> Command:
        self.counts[f"decay: {reason}"] += 1
        factor = math.exp(-dt / self.config.decay_time_s)
        cmd = self._apply(stamp_ns, self.state * factor, "decay")
        self.last_reason = reason
        return Command(cmd.stamp_ns, cmd.thrusts_n, cmd.wrench, cmd.saturated, "decay", reason=reason)

    def _apply(self, stamp_ns: int, wrench: np.ndarray, mode: str, s_i: np.ndarray | None = None) -> Command:
        alloc = self.allocator.allocate(wrench)
        self.state = alloc.wrench.copy()
        self.counts[mode] += 1
        self.last_mode, self.last_reason = mode, ""
        if alloc.saturated:
            self.counts["saturated"] += 1
        return Command(stamp_ns, alloc.thrusts_n, alloc.wrench, alloc.saturated, mode, s_i)
