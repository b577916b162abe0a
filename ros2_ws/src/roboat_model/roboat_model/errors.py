"""One error type for bad configuration, with a one-line message that names the field.

Every loader and validator in the project raises :class:`ConfigError` instead of letting numpy or
YAML fail deep inside; nodes and the orchestrator print ``str(err)`` and exit non-zero before
anything starts.
"""

from __future__ import annotations

import math
from typing import Any, Mapping


class ConfigError(ValueError):
    """Invalid configuration; ``str(err)`` is ``"<field>: <what is wrong>"`` on one line."""

    def __init__(self, field: str, problem: str) -> None:
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}")


def require_field(mapping: Mapping[str, Any], key: str, prefix: str) -> Any:
    if not isinstance(mapping, Mapping):
        raise ConfigError(prefix, f"expected a mapping, got {type(mapping).__name__}")
    if key not in mapping:
        raise ConfigError(f"{prefix}.{key}", "missing")
    return mapping[key]


def as_float(value: Any, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(field, f"expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(field, f"must be finite, got {value}")
    return value


def as_positive(value: Any, field: str) -> float:
    value = as_float(value, field)
    if value <= 0.0:
        raise ConfigError(field, f"must be > 0, got {value:g}")
    return value


def as_non_negative(value: Any, field: str) -> float:
    value = as_float(value, field)
    if value < 0.0:
        raise ConfigError(field, f"must be >= 0, got {value:g}")
    return value


def as_int(value: Any, field: str, minimum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(field, f"expected an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise ConfigError(field, f"must be >= {minimum}, got {value}")
    return value
