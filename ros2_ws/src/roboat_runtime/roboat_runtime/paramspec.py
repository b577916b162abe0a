"""Declarative node parameters (Nav2's parameter-handler idea, as data).

Each node type lists its parameters once as :class:`ParamSpec` (name, default, unit, range,
description, role). ``roboat_runtime.ros.params`` declares them on a node with descriptors; the
same specs validate values, generate each node type's YAML, and document. Kept free of rclpy so
tests and tools read the specs without ROS.

Roles (who sets a value in a run; a node started by hand reads every role from its file alike):

* ``own``     the node's own setting: a user sets it with ``--set TYPE.KEY=VALUE``;
* ``team``    a fact of the whole team, the same in every node that declares it (N, the structure's
              dimensions, the control rate, the module parameters): the team plan sets it once;
* ``derived`` what the orchestrator derives for the run from the layout, the command line or
              another node type's settings (the leader's offset, its copy of the followers' variant,
              the plant's seed): never set directly.

``advanced`` marks tuning and research keys (robot_localization's ``[ADVANCED]``): a user who
does not know why to change one leaves it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import yaml

from roboat_model.errors import ConfigError


ROLES = ("own", "team", "derived")


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: Any  # bool | int | float | str | list[float] | list[str] | list[int]
    description: str
    unit: str = ""
    min: float | None = None
    max: float | None = None
    choices: tuple[str, ...] | None = None
    item: type | None = None  # element type of a list parameter (needed when the default is empty)
    role: str = "own"  # one of ROLES (module docstring)
    advanced: bool = False  # a tuning or research key ([ADVANCED] in the YAML)

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise ValueError(f"{self.name}: role must be one of {', '.join(ROLES)}, got {self.role!r}")

    @property
    def kind(self) -> type:
        if isinstance(self.default, (list, tuple)):
            return list
        return type(self.default)

    def describe(self) -> str:
        unit = f" [{self.unit}]" if self.unit else ""
        rng = ""
        if self.min is not None or self.max is not None:
            rng = f" range [{'-inf' if self.min is None else self.min}, {'inf' if self.max is None else self.max}]"
        if self.choices:
            rng = f" one of {', '.join(self.choices)}"
        return f"{self.description}{unit}{rng}"


def coerce(spec: ParamSpec, value: Any, owner: str) -> Any:
    """Check one value against its spec; ints are accepted for floats. Raises ConfigError."""
    field = f"{owner}.{spec.name}"
    kind = spec.kind
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(field, f"expected true or false, got {value!r}")
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(field, f"expected a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(field, f"must be finite, got {value}")
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(field, f"expected an integer, got {value!r}")
    elif kind is str:
        if not isinstance(value, str):
            raise ConfigError(field, f"expected a string, got {value!r}")
        if spec.choices and value not in spec.choices:
            raise ConfigError(field, f"must be one of {', '.join(spec.choices)}, got {value!r}")
        return value
    elif kind is list:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(field, f"expected a list, got {value!r}")
        value = list(value)
        item_type = spec.item or (type(spec.default[0]) if spec.default else None)
        if item_type is float:
            # a typed list for ROS: [1, 0.5] (YAML: an int and a double) is not a double array
            if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
                raise ConfigError(field, f"expected a list of numbers, got {value!r}")
            value = [float(v) for v in value]
        elif item_type is not None and any(type(v) is not item_type for v in value):
            raise ConfigError(field, f"expected a list of {item_type.__name__}, got {value!r}")
        for item in value:
            if isinstance(item, float) and not math.isfinite(item):
                raise ConfigError(field, f"must hold finite numbers, got {item}")
        return value
    if spec.min is not None and value < spec.min:
        raise ConfigError(field, f"must be >= {spec.min:g}{' ' + spec.unit if spec.unit else ''}, got {value:g}")
    if spec.max is not None and value > spec.max:
        raise ConfigError(field, f"must be <= {spec.max:g}{' ' + spec.unit if spec.unit else ''}, got {value:g}")
    return value


def resolve(specs: Sequence[ParamSpec], values: Mapping[str, Any], owner: str) -> dict[str, Any]:
    """Defaults overlaid with ``values``, each checked. Unknown keys are an error."""
    known = {s.name for s in specs}
    for key in values:
        if key not in known and key != "use_sim_time":
            raise ConfigError(f"{owner}.{key}", "unknown parameter")
    return {s.name: coerce(s, values.get(s.name, s.default), owner) for s in specs}


def ros_parameters(path: str | Path) -> dict[str, dict[str, Any]]:
    """``node pattern -> {key: value}`` of a ROS 2 parameter YAML file."""
    data = yaml.safe_load(Path(path).read_text()) or {}
    out: dict[str, dict[str, Any]] = {}
    for pattern, body in data.items():
        if not isinstance(body, Mapping) or "ros__parameters" not in body:
            raise ConfigError(str(path), f"{pattern!r} has no ros__parameters")
        out[str(pattern)] = _flatten(body["ros__parameters"])
    return out


def _flatten(mapping: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(_flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def spec_table(specs: Iterable[ParamSpec]) -> str:
    rows = ["| parameter | default | unit | description |", "|---|---|---|---|"]
    for s in specs:
        rows.append(f"| `{s.name}` | `{s.default!r}` | {s.unit or '—'} | {s.describe()} |")
    return "\n".join(rows)
