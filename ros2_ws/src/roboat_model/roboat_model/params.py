"""Roboat module parameters: the one dataclass every node builds its model from.

Loaded from ``config/module.yaml`` (units in the file's comments). Symbols follow the paper's
eq. ``GeneralUSVDynamics`` and Fossen: ``m11, m22, m33`` are the diagonal of the added mass and
inertia matrix M, ``X_u, Y_v, N_omega`` the diagonal of the linear drag matrix D, ``a, b`` the
thruster spacings of eq. ``AppliedForceMaxtrix``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Mapping

import yaml

from roboat_model.errors import ConfigError, as_positive, require_field
from roboat_model.paths import package_config

_FIELDS = (
    "mass_kg",
    "length_a_m",
    "width_b_m",
    "height_m",
    "thrust_max_n",
    "m11_kg",
    "m22_kg",
    "m33_kgm2",
    "x_u_ns_per_m",
    "y_v_ns_per_m",
    "n_r_nms_per_rad",
)


@dataclass(frozen=True)
class ModuleParams:
    """One homogeneous Roboat module (SI units)."""

    mass_kg: float
    length_a_m: float
    width_b_m: float
    height_m: float
    thrust_max_n: float
    m11_kg: float
    m22_kg: float
    m33_kgm2: float
    x_u_ns_per_m: float
    y_v_ns_per_m: float
    n_r_nms_per_rad: float

    def __post_init__(self) -> None:
        for name in _FIELDS:
            as_positive(getattr(self, name), f"module.{name}")
        # Added mass only adds: M's diagonal can't be below the rigid-body values.
        if self.m11_kg < self.mass_kg:
            raise ConfigError("module.m11_kg", f"must be >= mass_kg ({self.mass_kg:g}), got {self.m11_kg:g}")
        if self.m22_kg < self.mass_kg:
            raise ConfigError("module.m22_kg", f"must be >= mass_kg ({self.mass_kg:g}), got {self.m22_kg:g}")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def module_params_from_mapping(data: Mapping[str, Any], source: str = "module") -> ModuleParams:
    if not isinstance(data, Mapping):
        raise ConfigError(source, f"expected a mapping of parameters, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_FIELDS))
    if unknown:
        raise ConfigError(f"module.{unknown[0]}", "unknown parameter")
    values = {name: as_positive(require_field(data, name, "module"), f"module.{name}") for name in _FIELDS}
    return ModuleParams(**values)


def default_module_params_path() -> Path:
    return package_config("roboat_model", "module.yaml")


def read_module_file(path: Path) -> Any:
    """The parsed YAML of a module parameter file (an empty file reads as {}); ConfigError
    naming ``module_params_file`` when it cannot be read or parsed."""
    try:
        text = path.read_text()
    except OSError as err:
        raise ConfigError("module_params_file", f"cannot read {path}: {err.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        line = getattr(getattr(err, "problem_mark", None), "line", None)
        where = f" (line {line + 1})" if line is not None else ""
        raise ConfigError("module_params_file", f"{path} is not valid YAML{where}") from None
    return {} if data is None else data


def load_module_params(path: str | Path | None = None) -> ModuleParams:
    """Load and validate a module parameter file (default: the installed ``module.yaml``)."""
    path = Path(path) if path else default_module_params_path()
    return module_params_from_mapping(read_module_file(path), source=str(path))
