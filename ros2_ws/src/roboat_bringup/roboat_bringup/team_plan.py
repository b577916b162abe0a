"""The team plan: one frozen description of a run's team, built once from the scenario and the
command line, from which every node type's parameters are derived (pure: nothing starts here).

What the plan fixes once (``TeamPlan``): N and the layout (each robot's offset, of which only the
leader is told its own), the module parameters, the control rate, the followers' variant and so
the leader's model of them. Each node type's values (``params/<type>.yaml`` in the run directory)
are then, by the role of each parameter (``roboat_runtime.paramspec``):

* ``own``: the spec's default <- the scenario's value <- ``--set TYPE.KEY=VALUE``;
* ``team``: the team's fact, the same for every node type that declares it;
* ``derived``: computed here for the run (the plant's seed and start pose, the leader's offset and
  its copy of the followers' variant under ``followers.``, the recorder's topics, ...).

A scenario value or ``--set`` entry for a team fact or a derived value is refused before anything
starts, naming the field and where it is set instead (``--robots``, ``--set team.control_rate_hz``,
``--seed``, the follower's own key, ...): nothing can be set in two places, and no node can be
told a different team from the others. Each node type's values are then checked by its own config
function, so a bad value stops here with one line naming the field.
"""

from __future__ import annotations

import importlib
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from roboat_bringup.faults import plant_fault_params
from roboat_bringup.node_types import NODE_TYPES
from roboat_bringup.fit import check_fit
from roboat_bringup.scenarios import MAX_DURATION_S, DEFAULT_SCENARIO, Scenario, get_scenario, with_trajectory
from roboat_bringup.watchdog import DEFAULT_MAX_POSITION_ERROR_M
from roboat_follower.variant import VARIANT_KEYS, FollowerVariant, variant_from_values
from roboat_leader.leader_config import FOLLOWERS_PREFIX
from roboat_leader.team_model import team_model_for
from roboat_model.errors import ConfigError
from roboat_model.identification import TEAM_MANOEUVRE
from roboat_model.layout import Layout, parse_layout, rectangle_layout
from roboat_model.params import ModuleParams, load_module_params
from roboat_model.trajectory_io import load_csv
from roboat_runtime import contract
from roboat_runtime.paramspec import ParamSpec, resolve
from roboat_sim.environment import DEFAULT_ENVIRONMENT, channel_from_banks, get_environment

MODES = ("lockstep", "realtime")
PLANTS = ("sim", "none")
MAX_ROBOT_PROCESSES = 8  # Fast DDS LOCALHOST discovery tops out near 32 participants
# The largest team: the largest the scaling bench has run on a 2-core machine (``./scripts/roboat
# bench --only scaling``: 129 robots in the basin, ready in about a minute, 1.4 GB). Beyond it nothing
# was measured; 1 000 robots were not ready after 240 s and took 5.2 GB.
MAX_ROBOTS = 129
TEAM = "team"  # the --set prefix of the team's settable facts
TEAM_SETTABLE = {"control_rate_hz": 10.0}  # team.KEY -> its default

# where a team fact or a derived value is set instead (the refusal names it)
SET_INSTEAD = {
    "robots": "--robots or --layout", "structure_length_m": "--layout", "structure_width_m": "--layout",
    "structure_second_moments_m2": "--layout", "control_rate_hz": "--set team.control_rate_hz=HZ",
    "module_params_file": "--module-params", "layout": "--layout or --robots", "layout_rows": "--layout",
    "mode": "--mode", "noise_preset": "--noise", "seed": "--seed", "initial_pose": "--trajectory (its first pose)",
    "duration_s": "--duration", "autostart": "the orchestrator (it starts the plant)",
    "start_min_subscribers": "--no-record", "leader_offset_x_m": "--layout", "leader_offset_y_m": "--layout",
    "reference_file": "--trajectory", "reference_start_s": "--mode", "output_dir": "--out", "scene_file": "the scenario (the orchestrator writes it)",
    "topics": "the topic contract", "fault_thrusters": "--fault thruster:ROBOT:NAME@T",
    "fault_dropouts": "--fault dropout:ROBOT:imu|odom@T1-T2", "environment": "--environment",
    "channel_centreline_m": "the scenario (its two banks)", "channel_half_width_m": "the scenario (its two banks)",
}


@dataclass(frozen=True)
class RunOptions:
    scenario: str = DEFAULT_SCENARIO
    robots: int | None = None
    layout: str | None = None
    duration_s: float | None = None
    seed: int = 1
    mode: str = "lockstep"
    noise: str = "paper"
    environment: str = DEFAULT_ENVIRONMENT  # the plant's environment preset (roboat_sim.environment)
    out: Path | None = None
    domain_id: int | None = None
    plant: str = "sim"
    record: bool = True
    sets: tuple[str, ...] = ()
    robots_per_process: int | None = None
    module_params_file: str = ""
    max_position_error_m: float = DEFAULT_MAX_POSITION_ERROR_M  # the watchdog's bound; 0 = off
    trajectory_file: str = ""  # a reference CSV (roboat_model.trajectory_io) in place of the scenario's
    faults: tuple[str, ...] = ()  # --fault specs (roboat_bringup.faults)
    respawn: bool = False  # restart a killed robot's process once it died
    # a team over several hosts (roboat_bringup.hosts, docs/deployment.md)
    only: tuple[str, ...] = ()  # --only: the parts this host runs (plant, recorder, robots:I-J)
    peers: tuple[str, ...] = ()  # --peers: every host's address, this one's included
    key_file: str = ""  # --key-file: the run's command key, the same file on every host


@dataclass(frozen=True)
class TeamPlan:
    options: RunOptions
    scenario: Scenario
    layout: Layout
    module: ModuleParams
    duration_s: float
    control_rate_hz: float
    followers: FollowerVariant  # what every follower runs (the defaults in a team of one)
    robot_groups: tuple[tuple[int, ...], ...]  # robots hosted together, one process each
    params: dict[str, dict[str, Any]]  # node type -> the values of its params/<type>.yaml
    mission_start_s: float = 0.0  # the reference's t = 0 on the run's clock (after the identification manoeuvre)
    notes: tuple[str, ...] = ()  # what the run says about its plan before it starts (and keeps in its manifest)

    @property
    def lockstep(self) -> bool:
        return self.options.mode == "lockstep"

    @property
    def with_plant(self) -> bool:
        return self.options.plant == "sim"

    @property
    def team_model(self) -> str:
        """What the leader's NMPC assumes of the followers (``roboat_leader.team_model``)."""
        return team_model_for(self.followers, self.layout.robots, 1.0 / self.control_rate_hz).kind


def declared_robots(spec: str) -> int | None:
    """The team size an ``LxW`` or ``squareN`` layout names (None for a preset)."""
    match = re.fullmatch(r"\s*(\d+)\s*x\s*(\d+)\s*|\s*square(\d+)\s*", spec)
    if match is None:
        return None
    return int(match.group(3)) if match.group(3) else int(match.group(1)) * int(match.group(2))


def layout_for(options: RunOptions, scenario: Scenario) -> Layout:
    if options.robots is not None and not 1 <= options.robots <= MAX_ROBOTS:
        raise ConfigError("robots", f"must be in 1..{MAX_ROBOTS} (the largest team measured on this machine), "
                          f"got {options.robots}")
    if options.layout:
        declared = declared_robots(options.layout)
        if declared is not None and declared > MAX_ROBOTS:  # refused before its cells are built
            raise ConfigError("layout", f"{options.layout}: {declared} robots, at most {MAX_ROBOTS} (the largest "
                              "team measured on this machine)")
        layout = parse_layout(options.layout)
        if options.robots is not None and options.robots != layout.robots:
            raise ConfigError("robots", f"--robots {options.robots} but layout {options.layout} has {layout.robots}")
    elif options.robots is not None:
        n = options.robots
        w = max(d for d in range(1, int(math.isqrt(n)) + 1) if n % d == 0)
        layout = rectangle_layout(n // w, w)  # the most compact rectangle, longer along x
    else:
        layout = parse_layout(scenario.layout)
    if layout.robots > MAX_ROBOTS:
        raise ConfigError("layout", f"{options.layout}: {layout.robots} robots, at most {MAX_ROBOTS} (the largest "
                          "team measured on this machine)")
    return layout


def check_team_fits(scenario: Scenario, layout: Layout, module: ModuleParams, duration_s: float) -> None:
    """The layout along the scenario's reference keeps clear of its walls (``roboat_bringup.fit``)."""
    what = f"{layout.robots} robots ({layout.l}x{layout.w})"
    check_fit(what, scenario.trajectory(), layout.offsets(module), module.length_a_m, module.width_b_m,
              [np.asarray(w, dtype=float) for w in scenario.walls], scenario.name, until_s=duration_s)


def robot_groups(robots: int, per_process: int | None) -> tuple[tuple[int, ...], ...]:
    """Robots hosted together: one process per robot for small teams, at most
    MAX_ROBOT_PROCESSES processes for large ones."""
    if per_process is None:
        per_process = 1 if robots <= 12 else math.ceil(robots / MAX_ROBOT_PROCESSES)
    if per_process < 1:
        raise ConfigError("robots_per_process", f"must be >= 1, got {per_process}")
    ids = list(range(1, robots + 1))
    return tuple(tuple(ids[i:i + per_process]) for i in range(0, robots, per_process))


_FLOAT_LITERAL = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def parse_set(entry: str) -> tuple[str, str, Any]:
    head, sep, raw = entry.partition("=")
    kind, dot, key = head.partition(".")
    if not sep or not dot or not key:
        raise ConfigError("set", f"expected TYPE.KEY=VALUE, got {entry!r}")
    if kind not in NODE_TYPES and kind != TEAM:
        raise ConfigError("set", f"unknown node type {kind!r} in {entry!r} (types: {', '.join((TEAM, *NODE_TYPES))})")
    if kind == TEAM and key not in TEAM_SETTABLE:
        raise ConfigError(f"set.{TEAM}.{key}", f"not a team setting (team settings: {', '.join(TEAM_SETTABLE)}; N "
                          "and the layout: --robots, --layout; the module parameters: --module-params)")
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


def team_facts(lay: Layout, module: ModuleParams) -> dict[str, Any]:
    """What the leader and the followers are told of the structure: Assumption 1, plus its second
    moments (for a full rectangle they are what the rectangle implies; for any other layout,
    canal65, the followers' moment correction needs them)."""
    dims = lay.dims(module)
    return {"robots": lay.robots, "structure_length_m": dims.length_m, "structure_width_m": dims.width_m,
            "structure_second_moments_m2": [round(v, 9) for v in lay.second_moments(module)]}


def recorded_topics(robots: int, lockstep: bool, with_plant: bool, faults: bool = False) -> dict[str, str]:
    names = contract.expected_topics(robots, with_sim=with_plant, faults=faults)
    if not (lockstep and with_plant):
        names.pop("/clock", None)
    names["/rosout"] = "rcl_interfaces/msg/Log"
    return names


def channel_params(scenario: Scenario) -> dict[str, Any]:
    """The plant's channel (the environment's current follows it) when the scenario's walls are a
    canal's two banks; open water otherwise."""
    channel = channel_from_banks(*scenario.walls) if len(scenario.walls) == 2 else None
    if channel is None:
        return {"channel_centreline_m": [], "channel_half_width_m": 0.0}
    return {"channel_centreline_m": [round(float(v), 4) for v in channel.centreline.reshape(-1)],
            "channel_half_width_m": round(channel.half_width_m, 4)}


def _specs(kind: str) -> dict[str, ParamSpec]:
    return {s.name: s for s in NODE_TYPES[kind].param_specs()}


def refusal(kind: str, key: str, spec: ParamSpec) -> ConfigError:
    """The one-line error for setting a team fact or a derived value on one node type."""
    if spec.role == "team":
        where = SET_INSTEAD.get(key, "the team plan")
        return ConfigError(f"{kind}.{key}", f"a team fact, the same for every node: set it once with {where}")
    if key.startswith(FOLLOWERS_PREFIX):
        own = key.removeprefix(FOLLOWERS_PREFIX)
        return ConfigError(f"{kind}.{key}", f"derived from the followers' own value: set follower.{own}")
    return ConfigError(f"{kind}.{key}", f"derived for each run: set it with {SET_INSTEAD.get(key, 'the orchestrator')}")


def own_values(kind: str, *layers: dict[str, Any]) -> dict[str, Any]:
    """The layers (scenario, then --set) of one node type's own values, later wins; a key the type
    does not declare, or one it declares as a team fact or derived value, is refused."""
    specs = _specs(kind)
    merged: dict[str, Any] = {}
    for layer in layers:
        for key, value in layer.items():
            spec = specs.get(key)
            if spec is None:
                raise ConfigError(f"{kind}.{key}", "unknown parameter")
            if spec.role != "own":
                raise refusal(kind, key, spec)
            merged[key] = value
    return merged


def _team_facts_of(kind: str, team: dict[str, Any]) -> dict[str, Any]:
    """The team's facts that ``kind`` declares as such."""
    specs = _specs(kind)
    return {k: v for k, v in team.items() if k in specs and specs[k].role == "team"}


def derived_params(plan_facts: dict[str, Any], own: dict[str, dict[str, Any]], run_dir: Path) -> dict[str, dict[str, Any]]:
    """Every node type's values: its own, the team's facts it declares, what is derived for it."""
    o: RunOptions = plan_facts["options"]
    lay: Layout = plan_facts["layout"]
    module: ModuleParams = plan_facts["module"]
    lockstep = o.mode == "lockstep"
    team = team_facts(lay, module) | {"control_rate_hz": plan_facts["control_rate_hz"],
                                      "module_params_file": o.module_params_file}
    offsets = lay.offsets(module)
    layout_value = o.layout or (plan_facts["scenario"].layout if o.robots is None else f"{lay.l}x{lay.w}")
    variant = resolve(NODE_TYPES["follower"].param_specs(), own["follower"], "follower")
    params = {
        # the truth plant's own module parameters default to the team's (--module-params)
        "plant": {"module_params_file": o.module_params_file} | own["plant"] | _team_facts_of("plant", team) | {
            "layout": layout_value, "mode": o.mode, "noise_preset": o.noise, "seed": o.seed,
            "environment": o.environment, **channel_params(plan_facts["scenario"]),
            "initial_pose": plan_facts["scenario"].start_pose, "duration_s": plan_facts["duration_s"],
            "autostart": False, "start_min_subscribers": 2 if o.record else 1,  # the EKF, and the recorder
            **plant_fault_params(o.faults),
        },
        "ekf": own["ekf"] | _team_facts_of("ekf", team),
        "leader": own["leader"] | _team_facts_of("leader", team) | {
            "leader_offset_x_m": float(offsets[0, 0]), "leader_offset_y_m": float(offsets[0, 1]),
            "reference_file": str(run_dir / "reference.csv"),
            # lockstep time starts at 0 (after the identification manoeuvre, if the team runs it);
            # real time (wall-clock stamps) starts at the first estimate
            "reference_start_s": plan_facts["mission_start_s"] if lockstep else -1.0,
            **{FOLLOWERS_PREFIX + key: variant[key] for key in VARIANT_KEYS},
        },
        "follower": own["follower"] | _team_facts_of("follower", team),
        "recorder": own["recorder"] | _team_facts_of("recorder", team) | {
            "output_dir": str(run_dir / "bag"), "scene_file": str(run_dir / "scene.json"),
            "topics": [f"{name}|{t}" for name, t in
                       recorded_topics(lay.robots, lockstep, o.plant == "sim", bool(o.faults)).items()],
        },
    }
    return params


def validate_node_params(kind: str, values: dict[str, Any]) -> dict[str, Any]:
    """Check ``values`` as the node would (specs, then the node's own config function)."""
    node_type = NODE_TYPES[kind]
    resolved = resolve(node_type.param_specs(), values, kind)
    config_module = importlib.import_module(node_type.config_module)
    check = getattr(config_module, f"{kind}_config", None)
    if check is not None:
        check(dict(resolved))
    if "use_sim_time" in values:
        resolved["use_sim_time"] = bool(values["use_sim_time"])
    return resolved


# After the identification manoeuvre the leader brings the team back to the reference's first pose
# on a planned way (roboat_leader.reference_window, the lead-in): the open-loop manoeuvre drifts with
# any current (1 m in its 10.6 s at 0.1 m/s), and the mission starts from its start pose.
RETURN_TO_START_S = 10.0


def _mission_start_s(follower_own: dict[str, Any], options: RunOptions) -> float:
    """When the reference starts on the run's clock: after the team's identification manoeuvre
    (``roboat_model.identification``) and RETURN_TO_START_S if the followers run it, else at 0. The
    manoeuvre needs the team's common start instant, which only lockstep time gives every robot
    (sim time 0)."""
    variant = variant_from_values(resolve(NODE_TYPES["follower"].param_specs(), follower_own, "follower"))
    if not variant.identifies:
        return 0.0
    if options.mode != "lockstep":
        raise ConfigError("follower.identification", "manoeuvre needs the team's common start instant, which only "
                          "--mode lockstep gives every robot (sim time 0); use identification none in real time")
    return TEAM_MANOEUVRE.end_s + RETURN_TO_START_S


def _for_mode(params: dict[str, dict[str, Any]], sets: dict[str, dict[str, Any]],
              mode: str) -> tuple[dict[str, dict[str, Any]], tuple[str, ...]]:
    """A scenario's parameters for this mode, and what the run must tell about them. A scenario's
    identification manoeuvre needs the team's common start instant, which only lockstep gives:
    in real time the followers keep the model as given (said, not refused: the user did not ask
    for the manoeuvre; a --set that does is refused by _mission_start_s)."""
    follower = params.get("follower", {})
    if (mode == "lockstep" or follower.get("identification") != "manoeuvre"
            or "identification" in sets.get("follower", {})):
        return params, ()
    trimmed = dict(params) | {"follower": {k: v for k, v in follower.items() if k != "identification"}}
    return trimmed, ("the scenario's identification manoeuvre needs the team's common start instant, which only "
                     "--mode lockstep has: the followers keep the model as given",)


def build_team_plan(options: RunOptions, run_dir: Path) -> TeamPlan:
    if options.mode not in MODES:
        raise ConfigError("mode", f"must be one of {', '.join(MODES)}, got {options.mode!r}")
    if options.plant not in PLANTS:
        raise ConfigError("plant", f"must be one of {', '.join(PLANTS)}, got {options.plant!r}")
    get_environment(options.environment)  # an unknown preset: one line listing the presets
    if options.plant != "sim" and options.environment != DEFAULT_ENVIRONMENT:
        raise ConfigError("environment", f"{options.environment!r} is the simulated plant's: with --plant "
                          f"{options.plant} the water is real (leave --environment out)")
    if options.duration_s is not None and not 0 < options.duration_s <= MAX_DURATION_S:
        raise ConfigError("duration", f"must be in (0, {MAX_DURATION_S:g}] s, got {options.duration_s}")
    if not (math.isfinite(options.max_position_error_m) and options.max_position_error_m >= 0):
        raise ConfigError("max_error", f"must be >= 0 m (0 = no watchdog), got {options.max_position_error_m}")
    sets: dict[str, dict[str, Any]] = {}
    for entry in options.sets:
        kind, key, value = parse_set(entry)
        sets.setdefault(kind, {})[key] = value
    scenario = get_scenario(options.scenario)
    if options.trajectory_file:
        scenario = with_trajectory(scenario, load_csv(options.trajectory_file, "trajectory"), options.trajectory_file)
    scenario_params, notes = _for_mode(scenario.params, sets, options.mode)
    own = {kind: own_values(kind, scenario_params.get(kind, {}), sets.get(kind, {})) for kind in NODE_TYPES}
    module = load_module_params(options.module_params_file or None)
    layout = layout_for(options, scenario)
    check_team_fits(scenario, layout, module, options.duration_s or scenario.duration_s)
    mission_start_s = _mission_start_s(own["follower"], options)
    facts = {"options": options, "scenario": scenario, "layout": layout, "module": module,
             "mission_start_s": mission_start_s,
             "duration_s": mission_start_s + (options.duration_s or scenario.duration_s),
             "control_rate_hz": sets.get(TEAM, {}).get("control_rate_hz", TEAM_SETTABLE["control_rate_hz"])}
    params = derived_params(facts, own, run_dir)
    kinds = [k for k in NODE_TYPES if k != "follower" or layout.robots > 1]  # a team of one has no follower
    checked = {}
    for kind in kinds:
        checked[kind] = validate_node_params(kind, params[kind] | {"use_sim_time": options.mode == "lockstep"})
    followers = variant_from_values(checked["follower"]) if "follower" in checked else FollowerVariant()
    return TeamPlan(options, scenario, layout, module, facts["duration_s"], float(checked["ekf"]["control_rate_hz"]),
                    followers, robot_groups(layout.robots, options.robots_per_process), checked, mission_start_s,
                    notes)
