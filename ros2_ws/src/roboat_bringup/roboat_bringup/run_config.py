"""From the command line to a complete, validated run plan (pure: nothing starts here).

Parameter values of every node type are merged in this order, later wins:
the node type's declared defaults <- its package YAML (``config/<node>.yaml``) <- what the run
implies (layout, N, mode, seed, reference, ...) <- the scenario's own values <- ``--set
type.key=value``. Each node type's values are then checked by its own config function, so a bad
configuration stops here, with one line naming the field, before any process starts.
"""

from __future__ import annotations

import importlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from roboat_bringup.node_types import NODE_TYPES
from roboat_bringup.scenarios import DEFAULT_SCENARIO, Scenario, get_scenario, with_trajectory
from roboat_bringup.watchdog import DEFAULT_MAX_POSITION_ERROR_M
from roboat_runtime import contract
from roboat_model.errors import ConfigError
from roboat_model.layout import Layout, parse_layout, rectangle_layout
from roboat_model.params import ModuleParams, load_module_params
from roboat_runtime.paramspec import resolve, ros_parameters
from roboat_model.trajectory_io import load_csv

MODES = ("lockstep", "realtime")
PLANTS = ("sim", "none")
MAX_ROBOT_PROCESSES = 8  # Fast DDS LOCALHOST discovery tops out near 32 participants


@dataclass(frozen=True)
class RunOptions:
    scenario: str = DEFAULT_SCENARIO
    robots: int | None = None
    layout: str | None = None
    duration_s: float | None = None
    seed: int = 1
    mode: str = "lockstep"
    noise: str = "paper"
    out: Path | None = None
    domain_id: int | None = None
    plant: str = "sim"
    record: bool = True
    sets: tuple[str, ...] = ()
    robots_per_process: int | None = None
    module_params_file: str = ""
    max_position_error_m: float = DEFAULT_MAX_POSITION_ERROR_M  # the watchdog's bound; 0 = off
    trajectory_file: str = ""  # a reference CSV (roboat_model.trajectory_io) in place of the scenario's


@dataclass
class RunPlan:
    options: RunOptions
    scenario: Scenario
    layout: Layout
    module: ModuleParams
    duration_s: float
    params: dict[str, dict[str, Any]] = field(default_factory=dict)  # node type -> values
    robot_groups: list[list[int]] = field(default_factory=list)

    @property
    def lockstep(self) -> bool:
        return self.options.mode == "lockstep"

    @property
    def with_plant(self) -> bool:
        return self.options.plant == "sim"


def layout_for(options: RunOptions, scenario: Scenario) -> Layout:
    if options.layout:
        layout = parse_layout(options.layout)
        if options.robots is not None and options.robots != layout.robots:
            raise ConfigError("robots", f"--robots {options.robots} but layout {options.layout} has {layout.robots}")
        return layout
    if options.robots is not None:
        if options.robots < 1:
            raise ConfigError("robots", f"must be >= 1, got {options.robots}")
        n = options.robots
        w = max(d for d in range(1, int(math.isqrt(n)) + 1) if n % d == 0)
        return rectangle_layout(n // w, w)  # the most compact rectangle, longer along x
    return parse_layout(scenario.layout)


def robot_groups(robots: int, per_process: int | None) -> list[list[int]]:
    """Robots hosted together: one process per robot for small teams, at most
    MAX_ROBOT_PROCESSES processes for large ones."""
    if per_process is None:
        per_process = 1 if robots <= 12 else math.ceil(robots / MAX_ROBOT_PROCESSES)
    if per_process < 1:
        raise ConfigError("robots_per_process", f"must be >= 1, got {per_process}")
    ids = list(range(1, robots + 1))
    return [ids[i:i + per_process] for i in range(0, robots, per_process)]


_FLOAT_LITERAL = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def parse_set(entry: str) -> tuple[str, str, Any]:
    head, sep, raw = entry.partition("=")
    kind, dot, key = head.partition(".")
    if not sep or not dot or not key:
        raise ConfigError("set", f"expected TYPE.KEY=VALUE, got {entry!r}")
    if kind not in NODE_TYPES:
        raise ConfigError("set", f"unknown node type {kind!r} in {entry!r} (types: {', '.join(NODE_TYPES)})")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError:
        raise ConfigError(f"set.{kind}.{key}", f"cannot parse value {raw!r}") from None
    return kind, key, _exponent_floats(value)


def _exponent_floats(value: Any) -> Any:
    """YAML 1.1 reads 1e-4 (no dot) as a string; on a command line it means the number."""
    if isinstance(value, list):
        return [_exponent_floats(v) for v in value]
    if isinstance(value, str) and _FLOAT_LITERAL.fullmatch(value.strip()):
        return float(value)
    return value


def package_defaults(kind: str) -> dict[str, Any]:
    try:
        files = ros_parameters(NODE_TYPES[kind].default_yaml())
    except FileNotFoundError:
        return {}
    return dict(files.get("/**", {}))


def team_params(lay: Layout, module: ModuleParams) -> dict[str, Any]:
    """What the leader and the followers are told of the structure: Assumption 1, plus its second
    moments (for a full rectangle they are what the rectangle implies; for any other layout,
    canal65, the followers' moment correction needs them)."""
    dims = lay.dims(module)
    return {"robots": lay.robots, "structure_length_m": dims.length_m, "structure_width_m": dims.width_m,
            "structure_second_moments_m2": [round(v, 9) for v in lay.second_moments(module)]}


def implied_params(plan: RunPlan, run_dir: Path) -> dict[str, dict[str, Any]]:
    o, lay, module = plan.options, plan.layout, plan.module
    offsets = lay.offsets(module)
    common = {"module_params_file": o.module_params_file, "use_sim_time": plan.lockstep}
    team = team_params(lay, module)
    layout_value = {"layout": o.layout or plan.scenario.layout} if (o.layout or o.robots is None) else {
        "layout": f"{lay.l}x{lay.w}"
    }
    topics = [f"{name}|{msg_type}" for name, msg_type in recorded_topics(plan).items()]
    return {
        "plant": common | layout_value | {
            "mode": o.mode, "noise_preset": o.noise, "seed": o.seed,
            "initial_pose": plan.scenario.start_pose, "duration_s": plan.duration_s, "autostart": False,
            "start_min_subscribers": 2 if o.record else 1,  # the EKF, and the recorder
        },
        "ekf": dict(common),
        "leader": common | team | {
            "leader_offset_x_m": float(offsets[0, 0]), "leader_offset_y_m": float(offsets[0, 1]),
            "reference_source": "file", "reference_file": str(run_dir / "reference.csv"),
            # lockstep time starts at 0; real time (wall-clock stamps) starts at the first estimate
            "reference_start_s": 0.0 if plan.lockstep else -1.0,
        },
        "follower": common | team,
        "recorder": {"use_sim_time": plan.lockstep, "output_dir": str(run_dir / "bag"), "topics": topics,
                     "exclude": ["/parameter_events"]},
    }


def recorded_topics(plan: RunPlan) -> dict[str, str]:
    names = contract.expected_topics(plan.layout.robots, with_sim=plan.with_plant)
    if not (plan.lockstep and plan.with_plant):
        names.pop("/clock", None)
    names["/rosout"] = "rcl_interfaces/msg/Log"
    return names


def build_plan(options: RunOptions, run_dir: Path) -> RunPlan:
    if options.mode not in MODES:
        raise ConfigError("mode", f"must be one of {', '.join(MODES)}, got {options.mode!r}")
    if options.plant not in PLANTS:
        raise ConfigError("plant", f"must be one of {', '.join(PLANTS)}, got {options.plant!r}")
    if options.duration_s is not None and not options.duration_s > 0:
        raise ConfigError("duration", f"must be > 0 s, got {options.duration_s}")
    if not (math.isfinite(options.max_position_error_m) and options.max_position_error_m >= 0):
        raise ConfigError("max_error", f"must be >= 0 m (0 = no watchdog), got {options.max_position_error_m}")
    scenario = get_scenario(options.scenario)
    if options.trajectory_file:
        scenario = with_trajectory(scenario, load_csv(options.trajectory_file, "trajectory"), options.trajectory_file)
    module = load_module_params(options.module_params_file or None)
    layout = layout_for(options, scenario)
    plan = RunPlan(options, scenario, layout, module, options.duration_s or scenario.duration_s)
    plan.robot_groups = robot_groups(layout.robots, options.robots_per_process)
    implied = implied_params(plan, run_dir)
    sets: dict[str, dict[str, Any]] = {}
    for entry in options.sets:
        kind, key, value = parse_set(entry)
        sets.setdefault(kind, {})[key] = value
    for kind in ("plant", "ekf", "follower", "leader", "recorder"):
        node_type = NODE_TYPES[kind]
        if kind == "leader":
            implied["leader"].update(leader_view_of_followers(plan.params["follower"]))
            if plan.with_plant:  # the simulated structure's dynamics, as the module's parameters are known
                implied["leader"]["structure_model"] = plan.params["plant"]["structure_model"]
        known = {s.name for s in node_type.param_specs()} | {"use_sim_time"}
        # a run implies shared values (robots, use_sim_time, ...) a node type may not declare;
        # those are dropped, but an unknown key in a package YAML, a scenario or --set fails
        implied_known = {k: v for k, v in implied.get(kind, {}).items() if k in known}
        merged = package_defaults(kind) | implied_known | scenario.params.get(kind, {}) | sets.get(kind, {})
        plan.params[kind] = validate_node_params(kind, merged)
    return plan


def leader_view_of_followers(follower: dict[str, Any]) -> dict[str, Any]:
    """What the leader's NMPC must assume of the followers, from how they are configured: their
    law and gain (the ``consensus`` team model), or the baseline they run."""
    baseline = follower.get("baseline", "none")
    return {
        "team_model": {"oracle": "team", "passive": "leader_only"}.get(baseline, "consensus"),
        "follower_law": follower["law"],
        "follower_convergence_gain": follower["convergence_gain"],
        "follower_model_scale": follower["model_scale"],
        # the followers' forces answer omega x r_i whatever their model; with the paper's model they
        # may leave their yaw rows uncorrected (moment_correction false: the paper's law verbatim)
        "follower_moment_correction": follower["structure_model"] == "modules" or follower["moment_correction"],
        # the corrected team yaw the NMPC predicts is the one the followers' correction leaves
        "structure_second_moments_m2": follower["structure_second_moments_m2"],
        "publish_oracle_wrench": baseline == "oracle",
    }


def validate_node_params(kind: str, values: dict[str, Any]) -> dict[str, Any]:
    """Check ``values`` as the node would (specs, then the node's own config function)."""
    node_type = NODE_TYPES[kind]
    specs = node_type.param_specs()
    resolved = resolve(specs, values, kind)
    config_module = importlib.import_module(node_type.config_module)
    check = getattr(config_module, f"{kind}_config", None)
    if check is not None:
        check(dict(resolved))
    if "use_sim_time" in values:
        resolved["use_sim_time"] = bool(values["use_sim_time"])
    return resolved
