"""The follower node's parameters (declared from PARAM_SPECS) and its frozen, validated config.

What a follower is told is Assumption 1 and the module's parameters: N (``robots``), l*a
(``structure_length_m``), w*b (``structure_width_m``) and ``module_params_file``; optionally the
structure's second moments (``structure_second_moments_m2``: one pair for the whole structure, for
layouts that are not a full rectangle). Nothing about its own position or about the other robots.
Those are team facts (role ``team``): the team plan sets them once for every node. What the
follower runs is its variant (``roboat_follower.variant``): law, model, model scale, baseline.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from roboat_model.allocation import PRIORITIES
from roboat_model.layout import SECOND_MOMENTS_DOC, StructureDims, second_moments_param
from roboat_runtime.paramspec import ParamSpec, resolve

from roboat_follower.variant import FollowerVariant, variant_from_values, variant_specs

OWNER = "follower"

PARAM_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("module_params_file", "", "module parameter YAML ('' = roboat_model's installed module.yaml)",
              role="team"),
    ParamSpec("control_rate_hz", 10.0, "control rate: the nominal period T of the law", "Hz", min=0.1, max=1000.0,
              role="team"),
    ParamSpec("robots", 3, "N: robots in the structure, leader included (Assumption 1)", min=2, max=1000,
              role="team"),
    ParamSpec("structure_length_m", 2.7, "l*a: the structure's length along x (Assumption 1)", "m", min=0.01,
              role="team"),
    ParamSpec("structure_width_m", 0.45, "w*b: the structure's width along y (Assumption 1)", "m", min=0.01,
              role="team"),
    ParamSpec("structure_second_moments_m2", [], SECOND_MOMENTS_DOC, "m^2", item=float, role="team"),
    *variant_specs(),
    ParamSpec("allocation_priority", "scale", "what to keep when the wrench is out of reach", choices=PRIORITIES,
              advanced=True),
    ParamSpec("estimate_timeout_s", 0.5, "an estimate older than this (node clock) is stale", "s", min=1e-3),
    ParamSpec("decay_time_s", 0.5, "time constant of the decay to zero on a NaN or stale estimate", "s", min=1e-3),
    ParamSpec("oracle_grace_s", 0.5, "baseline oracle: wall-clock wait for the leader's wrench of a "
              "stamp before commanding with the newest one received (if younger than "
              "estimate_timeout_s, else decaying)", "s", min=0.0, advanced=True),
)


@dataclass(frozen=True)
class FollowerConfig:
    module_params_file: str
    control_rate_hz: float
    robots: int
    structure_length_m: float
    structure_width_m: float
    structure_second_moments_m2: tuple[float, float] | None
    variant: FollowerVariant
    allocation_priority: str
    estimate_timeout_s: float
    decay_time_s: float
    oracle_grace_s: float

    @property
    def period_s(self) -> float:
        return 1.0 / self.control_rate_hz

    @property
    def dims(self) -> StructureDims:
        return StructureDims(self.robots, self.structure_length_m, self.structure_width_m,
                             self.structure_second_moments_m2)

    @property
    def model_stable(self) -> bool:
        """alpha < N / (N - 1): the law converges (see roboat_follower.consensus)."""
        return self.variant.stable(self.robots)


def follower_config(values: Mapping[str, Any]) -> FollowerConfig:
    """Defaults overlaid with ``values``, checked; raises ConfigError("follower.<field>: ...")."""
    v = resolve(PARAM_SPECS, values, OWNER)
    v["structure_second_moments_m2"] = second_moments_param(v["structure_second_moments_m2"], OWNER)
    v["variant"] = variant_from_values(v)
    return FollowerConfig(**{k: v[k] for k in FollowerConfig.__dataclass_fields__})
