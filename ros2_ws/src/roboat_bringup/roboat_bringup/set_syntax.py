"""A parameter value written the way ``--set TYPE.KEY=VALUE`` reads it back
(``team_plan.parse_set``, YAML): lists as ``[a,b]``, floats by their significant digits."""

from __future__ import annotations

from typing import Any


def set_value_text(value: Any, digits: int = 15) -> str:
    """15 digits give a float back exactly as the YAML parser reads it; fewer make it short."""
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(set_value_text(v, digits) for v in value) + "]"
    return format(value, f".{digits}g") if isinstance(value, float) else str(value)
