"""The followers' variant: which law, which model of the structure, which baseline (pure).

One set of named choices describes what every follower runs; the follower node reads it from its
own parameters, the leader from a copy under ``followers.`` that the team plan derives (the
leader's NMPC must predict the team those followers make, so it is never set apart from them).

* ``law``: ``paper`` - the paper's law (eq. DistributedControlLawWithLocalMeasurement) solved
  exactly over each period; ``fixed_gain`` - the same share update d_i += g (S_i / N - d_i) with a
  chosen per-period gain g = ``share_gain`` (``roboat_follower.consensus``).
* ``model``, the structure model a follower believes (Assumption 1 only, no position):
  ``paper_corrected`` - the paper's scaling laws with the yaw row corrected for the moment of the
  followers' own answers to a rotation (``roboat_model.structure.moment_corrected_model``);
  ``paper_verbatim`` - the paper's law as written, whose team yaw is unstable with local
  measurements; ``modules`` - N x the module model, the rigid-body sum seen through local
  measurements (exact with a composite plant).
* ``model_scale``: alpha, the followers' model is alpha x the chosen one (sensitivity studies).
* ``baseline``: ``none`` - the communication-free law; ``oracle`` - apply the leader's wrench
  broadcast on /baseline/leader_wrench; ``passive`` - apply nothing (experiment baselines outside
  the communication-free system).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from roboat_model.consensus_mode import LAWS, alpha_limit
from roboat_runtime.paramspec import ParamSpec

MODELS = ("paper_corrected", "paper_verbatim", "modules")
BASELINES = ("none", "oracle", "passive")
VARIANT_KEYS = ("law", "share_gain", "model", "model_scale", "baseline")


@dataclass(frozen=True)
class FollowerVariant:
    law: str = "paper"
    share_gain: float = 1.0  # g per control period, law fixed_gain only
    model: str = "paper_corrected"
    model_scale: float = 1.0  # alpha
    baseline: str = "none"

    @property
    def corrects_yaw(self) -> bool:
        """The followers' torque rows leave out the moment of their answers to a rotation (with the
        ``modules`` model their local sums are the rigid body's already)."""
        return self.model != "paper_verbatim"

    @property
    def structure_model(self) -> str:
        """The structure model (``roboat_model.structure``) whose dynamics these followers' law
        reproduces: ``composite`` for ``modules``, else ``paper``."""
        return "composite" if self.model == "modules" else "paper"

    def stable(self, robots: int) -> bool:
        """alpha < N / (N - 1): the law converges (``roboat_follower.consensus``)."""
        return robots < 2 or self.model_scale < alpha_limit(robots)


def variant_specs(prefix: str = "", role: str = "own") -> tuple[ParamSpec, ...]:
    """The variant's parameters, named ``prefix + key``: the follower's own (prefix ""), or the
    leader's derived copy (prefix "followers.", role "derived")."""
    copy = " (the followers' own value, copied by the team plan)" if role == "derived" else ""
    return (
        ParamSpec(prefix + "law", "paper", "paper: the paper's law solved exactly over each period; fixed_gain: the "
                  "share update with share_gain per period" + copy, choices=LAWS, role=role),
        ParamSpec(prefix + "share_gain", 1.0, "law fixed_gain: g, the fraction of the way to S/N per period (1 = "
                  "deadbeat agreement between followers)" + copy, min=1e-6, max=1.0, role=role, advanced=True),
        ParamSpec(prefix + "model", "paper_corrected", "the structure model a follower believes: paper_corrected "
                  "(the paper's scaling laws, yaw row corrected for the moment of the followers' answers to a "
                  "rotation), paper_verbatim (the paper's law as written: unstable team yaw), modules (N x the "
                  "module model: exact with a composite plant)" + copy, choices=MODELS, role=role),
        ParamSpec(prefix + "model_scale", 1.0, "alpha: the followers' model is alpha x model (sensitivity studies; "
                  "the law diverges for alpha >= N/(N-1))" + copy, min=0.01, max=100.0, role=role, advanced=True),
        ParamSpec(prefix + "baseline", "none", "none: the communication-free law; oracle: apply the leader's "
                  "wrench from /baseline/leader_wrench; passive: apply nothing (experiment baselines outside the "
                  "communication-free system)" + copy, choices=BASELINES, role=role),
    )


def variant_from_values(values: Mapping[str, Any], prefix: str = "") -> FollowerVariant:
    """The variant of checked parameter values (``paramspec.resolve`` of :func:`variant_specs`)."""
    return FollowerVariant(**{key: values[prefix + key] for key in VARIANT_KEYS})
