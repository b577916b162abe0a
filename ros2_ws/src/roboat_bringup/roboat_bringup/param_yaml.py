"""A node type's parameter file, rendered from its ``PARAM_SPECS`` (pure: no rclpy).

Each package's ``config/<node>.yaml`` is the output of :func:`render`, written by
``python -m roboat_bringup.docgen``; a unit test fails when a committed file differs, so the specs
are the one place a parameter's default, unit, range and description are written.

The file is a ROS 2 parameter file (``/**: ros__parameters:``) holding every default in spec
order, each key under a comment paragraph in robot_localization's ``params/ekf.yaml`` style: the
description, the unit in brackets, the range or the choices, and the tags ``[TEAM]``,
``[DERIVED]`` and ``[ADVANCED]`` (``roboat_runtime.paramspec``). Dotted names are written nested
(``followers:`` then ``law: ...``), which ``roboat_runtime.paramspec.ros_parameters`` and rcl read
back flat. Values are written so that both PyYAML and rcl read back the spec's default.

An empty list carries no element type: rcl reads ``[]`` as "not set" whatever the declared type
(the node keeps its own typed empty default), and rclpy infers a byte array from it. Empty double
arrays are still written ``[]``, as the hand-written files did and the nodes accept; any other
empty array is written as a commented-out key with a note. :func:`render` reads its output back
and raises if any value would not come back as the default.
"""

from __future__ import annotations

import json
import math
import re
import textwrap
from typing import Any, Iterable, Protocol, Sequence

import yaml

from roboat_runtime.paramspec import ParamSpec

WIDTH = 100
INDENT = "  "
TAG_TEXT = (
    ("[TEAM]", "a fact of the whole team: the orchestrator's team plan sets it for every node; a node "
               "started by hand must be given the team's value."),
    ("[DERIVED]", "the orchestrator derives it for each run; started by hand, set it yourself."),
    ("[ADVANCED]", "a tuning or research key: leave it unless you know why to change it."),
)

# Plain (unquoted) strings, values and keys: what PyYAML and rcl both read as this same string.
# Words YAML 1.1 or rcl would read as a bool, null or number are quoted.
_PLAIN = re.compile(r"[A-Za-z_/][A-Za-z0-9_./-]*")
_ITEM_NAMES = {str: "string", int: "integer", bool: "bool"}
_RESERVED = {"y", "n", "yes", "no", "on", "off", "true", "false", "null", "inf", "infinity", "nan"}


class NodeTypeLike(Protocol):
    name: str
    node_module: str
    node_class: str
    config_module: str

    def param_specs(self) -> list[Any]: ...


def render(node_type: NodeTypeLike) -> str:
    """The parameter file of ``node_type`` (a :class:`~roboat_bringup.node_types.NodeType`)."""
    specs = list(node_type.param_specs())
    header = [
        f"Parameters of the {node_type.name} node ({node_type.node_module}.{node_type.node_class}), "
        "every key at its default.",
        "",
        f"Generated from {node_type.config_module}.PARAM_SPECS by `python -m roboat_bringup.docgen`: "
        "do not edit by hand. Change the spec and re-run the command (tests/unit/test_node_yaml.py "
        "fails when this file is stale).",
        "",
        "Tags:",
    ]
    lines = [line for text in header for line in _comment(text, "")]
    tag_width = max(len(tag) for tag, _ in TAG_TEXT) + 2
    for tag, text in TAG_TEXT:
        wrapped = textwrap.wrap(text, WIDTH - 4 - tag_width, break_long_words=False, break_on_hyphens=False)
        for i, part in enumerate(wrapped):
            lines.append("#   " + (tag if i == 0 else "").ljust(tag_width) + part)
    lines += ["/**:", INDENT + "ros__parameters:"]
    body, _ = _mapping(_tree(specs), INDENT * 2)
    text = "\n".join(lines + body) + "\n"
    _check_round_trip(text, specs)
    return text


def comment_text(spec: ParamSpec) -> list[str]:
    """The comment paragraph above ``spec``'s key, without the ``#`` (one entry per line)."""
    tags = [t for t, on in (("[TEAM]", spec.role == "team"), ("[DERIVED]", spec.role == "derived"),
                            ("[ADVANCED]", spec.advanced)) if on]
    facts = []
    if spec.unit:
        facts.append(f"[{spec.unit}]")
    if spec.choices:
        facts.append("One of: " + ", ".join(spec.choices) + ".")
    elif spec.min is not None or spec.max is not None:
        low = "-inf" if spec.min is None else _number(spec.min)
        high = "inf" if spec.max is None else _number(spec.max)
        facts.append(f"Range [{low}, {high}].")
    paragraph = [" ".join(tags + [spec.description])]
    if facts:
        paragraph.append(" ".join(facts))
    return paragraph


def value_text(spec: ParamSpec) -> str | None:
    """``spec``'s default as a YAML flow value, or None when a parameter file cannot give it."""
    value = spec.default
    if isinstance(value, (list, tuple)):
        if not value and spec.item is not float:
            return None
        return "[" + ", ".join(_scalar(v) for v in value) + "]"
    return _scalar(value)


def _scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"a default must be finite, got {value}")
        text = repr(value)
        mantissa, e, exponent = text.partition("e")
        if e and "." not in mantissa:  # YAML 1.1 reads 1e-06 (no dot) as a string
            text = f"{mantissa}.0e{exponent}"
        return text
    if isinstance(value, str):
        if _PLAIN.fullmatch(value) and value.lower() not in _RESERVED:
            return value
        return json.dumps(value)  # a JSON string is a YAML double-quoted scalar
    raise ValueError(f"cannot write {value!r} ({type(value).__name__}) in a parameter file")


def _number(value: float) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


def _tree(specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """``a.b`` names as nested dicts; a group sits where its first key does in spec order."""
    root: dict[str, Any] = {}
    for spec in specs:
        *groups, leaf = spec.name.split(".")
        node = root
        for group in groups:
            node = node.setdefault(group, {})
            if not isinstance(node, dict):
                raise ValueError(f"{spec.name}: {group!r} is both a parameter and a group")
        if leaf in node:
            raise ValueError(f"{spec.name}: declared twice, or both a parameter and a group")
        node[leaf] = spec
    return root


def _mapping(tree: dict[str, Any], indent: str) -> tuple[list[str], bool]:
    """Lines of one mapping level, and whether any key in it is live (not commented out)."""
    lines: list[str] = []
    live = False
    for key, item in tree.items():
        if lines:
            lines.append("")
        if isinstance(item, dict):
            body, child_live = _mapping(item, indent + INDENT)
            lines += [f"{indent}{'' if child_live else '# '}{_scalar(key)}:"] + body
            live = live or child_live
            continue
        for text in comment_text(item):
            lines += _comment(text, indent)
        value = value_text(item)
        if value is None:
            kind = _ITEM_NAMES.get(item.item or str, "typed")
            lines += _comment(f"Left out: a parameter file cannot give an empty {kind} array (rcl cannot "
                              "type it); the node's default is empty.", indent)
            lines.append(f"{indent}# {_scalar(key)}: []")
        else:
            lines.append(f"{indent}{_scalar(key)}: {value}")
            live = True
    return lines, live


def _comment(text: str, indent: str) -> list[str]:
    if not text:
        return [f"{indent}#"]
    width = WIDTH - len(indent) - 2
    return [f"{indent}# {part}" for part in
            textwrap.wrap(text, width, break_long_words=False, break_on_hyphens=False)]


def _check_round_trip(text: str, specs: Sequence[ParamSpec]) -> None:
    """The rendered file must read back to the defaults, types included, or it is not written."""
    read = _flat(yaml.safe_load(text)["/**"]["ros__parameters"] or {})
    want = {s.name: s.default for s in specs if value_text(s) is not None}
    for name, value in want.items():
        got = read.get(name, "<missing>")
        if _typed(got) != _typed(value):
            raise ValueError(f"{name}: the rendered file reads back {got!r}, the default is {value!r}")
    extra = set(read) - set(want)
    if extra:
        raise ValueError(f"the rendered file has undeclared keys {sorted(extra)}")


def _flat(mapping: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in mapping.items():
        if isinstance(value, dict):
            flat.update(_flat(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def _typed(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return ("list", tuple(_typed(v) for v in value))
    return (type(value).__name__, value)
