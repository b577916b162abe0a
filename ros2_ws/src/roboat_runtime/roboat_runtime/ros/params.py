"""Declare a node's :class:`~roboat_runtime.paramspec.ParamSpec` list with descriptors, read and check it."""

from __future__ import annotations

from typing import Any, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from roboat_runtime.paramspec import ParamSpec, coerce

_TYPES = {
    bool: ParameterType.PARAMETER_BOOL,
    int: ParameterType.PARAMETER_INTEGER,
    float: ParameterType.PARAMETER_DOUBLE,
    str: ParameterType.PARAMETER_STRING,
}
_ARRAY_TYPES = {
    float: Parameter.Type.DOUBLE_ARRAY,
    int: Parameter.Type.INTEGER_ARRAY,
    str: Parameter.Type.STRING_ARRAY,
    bool: Parameter.Type.BOOL_ARRAY,
}


def descriptor(spec: ParamSpec, read_only: bool = True, ranges: bool = True) -> ParameterDescriptor:
    # An empty-list default carries no type, so rclpy needs the array type declared (and static);
    # everything else is dynamically typed: we type-check ourselves, so `rate_hz: 10` is accepted
    # for a double.
    empty_list = spec.kind is list and not spec.default
    desc = ParameterDescriptor(
        name=spec.name,
        description=spec.describe(),
        read_only=read_only,  # read once at start: a node is restarted, not reconfigured
        dynamic_typing=not empty_list,
    )
    if spec.kind in _TYPES:
        desc.type = _TYPES[spec.kind]
    if empty_list:
        desc.type = _ARRAY_TYPES[spec.item or str].value
    if ranges and spec.kind is float and (spec.min is not None or spec.max is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(spec.min if spec.min is not None else -1e300),
            to_value=float(spec.max if spec.max is not None else 1e300),
            step=0.0,
        )]
    if ranges and spec.kind is int and (spec.min is not None or spec.max is not None):
        desc.integer_range = [IntegerRange(
            from_value=int(spec.min if spec.min is not None else -(2**62)),
            to_value=int(spec.max if spec.max is not None else 2**62),
            step=1,
        )]
    return desc


def _default(spec: ParamSpec) -> Any:
    if spec.kind is list:
        if not spec.default:
            item = spec.item or str
            return _ARRAY_TYPES[item]
        return list(spec.default)
    return spec.default


def declare_parameters(node: Node, specs: Sequence[ParamSpec], owner: str) -> dict[str, Any]:
    """Declare every spec on ``node`` and return the checked values (raises ConfigError).

    Values are checked by :func:`coerce` (a one-line ConfigError naming ``owner.name``) before the
    ranged, read-only descriptor is applied, so a bad YAML value never surfaces as an rclpy
    traceback, and tools still see units and ranges.
    """
    values: dict[str, Any] = {}
    for spec in specs:
        param = node.declare_parameter(spec.name, _default(spec), descriptor(spec, read_only=False, ranges=False))
        try:
            raw = param.value
        except ParameterUninitializedException:
            raw = None
        if raw is None and spec.kind is list:  # an empty-list default and no override
            raw = []
            node.set_parameters([Parameter(spec.name, _ARRAY_TYPES[spec.item or str], [])])
        value = coerce(spec, raw, owner)
        if spec.kind is float and not isinstance(raw, float):
            node.set_parameters([Parameter(spec.name, Parameter.Type.DOUBLE, value)])
        node.set_descriptor(spec.name, descriptor(spec, read_only=True))
        values[spec.name] = value
    return values
