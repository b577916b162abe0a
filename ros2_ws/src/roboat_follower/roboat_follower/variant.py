"""The followers' variant: which law, which model of the structure, which baseline (pure).

One set of named choices describes what every follower runs; the follower node reads it from its
own parameters, the leader from a copy under ``followers.`` that the team plan derives (the
leader's NMPC must predict the team those followers make, so it is never set apart from them).

* ``law``: ``paper`` - the paper's law (eq. DistributedControlLawWithLocalMeasurement) solved
  exactly over each period; ``fixed_gain`` - the same share update d_i += g (S_i / N - d_i) with a
  chosen per-period gain g = ``share_gain`` (``roboat_follower.consensus``); ``margin`` - the paper's
  law applying the fraction c = min(1, L* N / (N - 1)) of its share, L* = ``loop_gain``: the
  followers' loop gain, and with it the team's stability margin, no longer shrinks with N
  (docs/design.md, "Followers robust to model error").
* ``model``, the structure model a follower believes (Assumption 1 only, no position):
  ``paper_corrected`` - the paper's scaling laws with the yaw row corrected for the moment of the
  followers' own answers to a rotation (``roboat_model.structure.moment_corrected_model``);
  ``paper_verbatim`` - the paper's law as written, whose team yaw is unstable with local
  measurements; ``modules`` - N x the module model, the rigid-body sum seen through local
  measurements (exact with a composite plant).
* ``model_scale``: alpha, the followers' model is alpha x the chosen one (sensitivity studies).
* ``identification``: ``none`` - the model as given; ``manoeuvre`` - the whole team applies the
  known wrench of ``roboat_model.identification.Manoeuvre`` from the start, every robot fits its
  model's scale per axis from its own motion, and the mission starts after it (lockstep runs).
* ``baseline``: ``none`` - the communication-free law; ``oracle`` - apply the leader's wrench
  broadcast on /baseline/leader_wrench; ``passive`` - apply nothing (experiment baselines outside
  the communication-free system).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from roboat_model.consensus_mode import LAWS, alpha_limit, effective_alpha, share_scale
from roboat_runtime.paramspec import ParamSpec

MODELS = ("paper_corrected", "paper_verbatim", "modules")
IDENTIFICATIONS = ("none", "manoeuvre")
BASELINES = ("none", "oracle", "passive")
VARIANT_KEYS = ("law", "share_gain", "loop_gain", "model", "model_scale", "identification", "baseline")


@dataclass(frozen=True)
class FollowerVariant:
    law: str = "paper"
    share_gain: float = 1.0  # g per control period, law fixed_gain only
    loop_gain: float = 0.8  # L*, the followers' loop gain at most, law margin only
    model: str = "paper_corrected"
    model_scale: float = 1.0  # alpha
    identification: str = "none"  # none | manoeuvre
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

    def share_scale(self, robots: int) -> float:
        """c: the fraction of its measured share S / N a follower applies."""
        return share_scale(self.law, robots, self.loop_gain)

    @property
    def identifies(self) -> bool:
        """The team runs the identification manoeuvre before the mission."""
        return self.identification == "manoeuvre" and self.baseline == "none"

    def effective_alpha(self, robots: int) -> float:
        """c alpha: the model scale the consensus' common-mode formulas take for this variant. With
        the manoeuvre the followers divide their model by the scale they identified, so the leader
        predicts them with alpha = 1 (their estimate's error is what remains)."""
        alpha = 1.0 if self.identifies else self.model_scale
        return effective_alpha(self.law, robots, self.loop_gain, alpha)

    def stable(self, robots: int) -> bool:
        """c alpha < N / (N - 1): the law converges (``roboat_follower.consensus``)."""
        return robots < 2 or self.effective_alpha(robots) < alpha_limit(robots)


def variant_specs(prefix: str = "", role: str = "own") -> tuple[ParamSpec, ...]:
    """The variant's parameters, named ``prefix + key``: the follower's own (prefix ""), or the
    leader's derived copy (prefix "followers.", role "derived")."""
    copy = " (the followers' own value, copied by the team plan)" if role == "derived" else ""
    return (
        ParamSpec(prefix + "law", "paper", "paper: the paper's law solved exactly over each period; fixed_gain: "
                  "the share update with share_gain per period; margin: the paper's law with the followers' loop "
                  "gain capped at loop_gain (the same as paper for N <= 1 / (1 - loop_gain))" + copy,
                  choices=LAWS, role=role),
        ParamSpec(prefix + "share_gain", 1.0, "law fixed_gain: g, the fraction of the way to S/N per period (1 = "
                  "deadbeat agreement between followers)" + copy, min=1e-6, max=1.0, role=role, advanced=True),
        ParamSpec(prefix + "loop_gain", 0.8, "law margin: L*, the followers' loop gain at most; the team is stable "
                  "while the followers' model is below 1 / L* x the truth, and they carry L* x (model / truth) "
                  "of the thrust" + copy, min=0.01, max=0.999, role=role),
        ParamSpec(prefix + "model", "paper_corrected", "the structure model a follower believes: paper_corrected "
                  "(the paper's scaling laws, yaw row corrected for the moment of the followers' answers to a "
                  "rotation), paper_verbatim (the paper's law as written: unstable team yaw), modules (N x the "
                  "module model: exact with a composite plant)" + copy, choices=MODELS, role=role),
        ParamSpec(prefix + "model_scale", 1.0, "alpha: the followers' model is alpha x model (sensitivity studies; "
                  "the law diverges for alpha >= N/(N-1))" + copy, min=0.01, max=100.0, role=role, advanced=True),
        ParamSpec(prefix + "identification", "none", "none: the model as given; manoeuvre: the whole team first "
                  "applies a known wrench (a doublet per axis, roboat_model.identification) and every robot fits "
                  "its model's scale per axis from its own motion; the mission starts after it (lockstep)" + copy,
                  choices=IDENTIFICATIONS, role=role),
        ParamSpec(prefix + "baseline", "none", "none: the communication-free law; oracle: apply the leader's "
                  "wrench from /baseline/leader_wrench; passive: apply nothing (experiment baselines outside the "
                  "communication-free system)" + copy, choices=BASELINES, role=role),
    )


def variant_from_values(values: Mapping[str, Any], prefix: str = "") -> FollowerVariant:
    """The variant of checked parameter values (``paramspec.resolve`` of :func:`variant_specs`)."""
    return FollowerVariant(**{key: values[prefix + key] for key in VARIANT_KEYS})
