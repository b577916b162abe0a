"""The follower node's parameters (declared from PARAM_SPECS) and its frozen, validated config.

What a follower is told is Assumption 1 and the module's parameters: N (``robots``), l*a
(``structure_length_m``), w*b (``structure_width_m``) and ``module_params_file``; optionally the
structure's second moments (``structure_second_moments_m2``: one pair for the whole structure, for
layouts that are not a full rectangle). Nothing about its own position or about the other robots.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from roboat_model.allocation import PRIORITIES
from roboat_model.errors import ConfigError
from roboat_model.layout import SECOND_MOMENTS_DOC, StructureDims, second_moments_param
from roboat_runtime.paramspec import ParamSpec, resolve

from roboat_follower.consensus import FOLLOWER_MODELS
from roboat_model.consensus_mode import LAWS, alpha_limit

BASELINES = ("none", "oracle", "passive")
OWNER = "follower"

PARAM_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("module_params_file", "", "module parameter YAML ('' = roboat_model's installed module.yaml)"),
    ParamSpec("control_rate_hz", 10.0, "control rate: the nominal period T of the law", "Hz", min=0.1, max=1000.0),
    ParamSpec("robots", 3, "N: robots in the structure, leader included (Assumption 1)", min=2, max=1000),
    ParamSpec("structure_length_m", 2.7, "l*a: the structure's length along x (Assumption 1)", "m", min=0.01),
    ParamSpec("structure_width_m", 0.45, "w*b: the structure's width along y (Assumption 1)", "m", min=0.01),
    ParamSpec("structure_second_moments_m2", [], SECOND_MOMENTS_DOC, "m^2", item=float),
    ParamSpec("law", "paper", "paper: exact solution of the paper's law over each period; "
              "discrete: share update with convergence_gain per period", choices=LAWS),
    ParamSpec("convergence_gain", 1.0, "law 'discrete': fraction of the way to S/N per period "
              "(1 = deadbeat agreement between followers)", min=0.0, max=1.0),
    ParamSpec("structure_model", "paper", "the followers' structure model: paper = the paper's scaling "
              "laws (eqs. Nmassmatrix, Ndrag); modules = N x the module model, the rigid-body sum seen "
              "through local measurements (needs no position; consistent with a composite plant)",
              choices=FOLLOWER_MODELS),
    ParamSpec("moment_correction", True, "structure_model paper: correct the law's yaw row for the moment "
              "of the followers' answers to a rotation (roboat_model.structure.moment_corrected_model; "
              "from Assumption 1 only). false = the paper's law verbatim, whose team yaw is unstable"),
    ParamSpec("model_scale", 1.0, "alpha: the followers' model is alpha x structure_model "
              "(sensitivity studies; stable only for alpha < N/(N-1))", min=0.01, max=100.0),
    ParamSpec("allocation_priority", "scale", "what to keep when the wrench is out of reach", choices=PRIORITIES),
    ParamSpec("estimate_timeout_s", 0.5, "an estimate older than this (node clock) is stale", "s", min=0.0),
    ParamSpec("decay_time_s", 0.5, "time constant of the decay to zero on a NaN or stale estimate", "s", min=0.0),
    ParamSpec("baseline", "none", "none: the communication-free law; oracle: apply the leader's "
              "wrench from /baseline/leader_wrench; passive: apply nothing (experiment baselines, "
              "outside the communication-free system)", choices=BASELINES),
    ParamSpec("oracle_grace_s", 0.5, "baseline oracle: wall-clock wait for the leader's wrench of a "
              "stamp before commanding with the newest one received (if younger than "
              "estimate_timeout_s, else decaying)", "s", min=0.0),
)


@dataclass(frozen=True)
class FollowerConfig:
    module_params_file: str
    control_rate_hz: float
    robots: int
    structure_length_m: float
    structure_width_m: float
    structure_second_moments_m2: tuple[float, float] | None
    law: str
    convergence_gain: float
    structure_model: str
    moment_correction: bool
    model_scale: float
    allocation_priority: str
    estimate_timeout_s: float
    decay_time_s: float
    baseline: str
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
        return self.model_scale < alpha_limit(self.robots)


def follower_config(values: Mapping[str, Any]) -> FollowerConfig:
    """Defaults overlaid with ``values``, checked; raises ConfigError("follower.<field>: ...")."""
    v = resolve(PARAM_SPECS, values, OWNER)
    if v["convergence_gain"] <= 0.0:
        raise ConfigError(f"{OWNER}.convergence_gain", f"must be > 0 (and <= 1), got {v['convergence_gain']:g}")
    if v["decay_time_s"] <= 0.0:
        raise ConfigError(f"{OWNER}.decay_time_s", f"must be > 0 s, got {v['decay_time_s']:g}")
    if v["estimate_timeout_s"] <= 0.0:
        raise ConfigError(f"{OWNER}.estimate_timeout_s", f"must be > 0 s, got {v['estimate_timeout_s']:g}")
    v["structure_second_moments_m2"] = second_moments_param(v["structure_second_moments_m2"], OWNER)
    return FollowerConfig(**{k: v[k] for k in FollowerConfig.__dataclass_fields__})
