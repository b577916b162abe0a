"""The truth plant: what the simulated water does beyond the controllers' model (no ROS).

The controllers' model (roboat_model.vessel, roboat_model.structure) is linear-drag, calm-water
and of identical modules. Real hulls are not, so the plant can add three things, each off by
default (then the plant integrates the controllers' model itself, bit for bit); the environment's
wind and wave wrench is the plant core's, added to the thrusters':

* Quadratic drag, Fossen's D(nu) = D_lin + D_quad |nu|: per module
  D_quad |nu| nu = [X_|u|u |u| u, Y_|v|v |v| v, N_|r|r |r| r], the form drag 0.5 rho C_d A |U| U
  of a bluff hull, beside the linear (skin-friction, low-speed) D_lin. The coefficients are optional
  keys of the plant's own module parameter file (``x_uu_ns2_per_m2`` [N s^2/m^2],
  ``y_vv_ns2_per_m2`` [N s^2/m^2], ``n_rr_nms2_per_rad2`` [N m s^2/rad^2]; absent = 0), read here and
  never by roboat_model.params, so the controllers' ModuleParams is unchanged. They scale to the
  structure like the linear drag: the paper's model applies [l X_|u|u, w Y_|v|v, l^3 N_|r|r] to the
  structure's nu; the composite rigid body sums each module's drag at its own velocity
  nu_i = H(r_i) nu, tau = -sum_i H_i^T D_quad,i |nu_i| nu_i.
* A water current [v_x, v_y] in map (Fossen 2011, ch. 10): constant (``plant.current_mps``), or an
  environment preset's (roboat_sim.environment), held over each control period. In body axes
  nu_c = R(psi)^T [v_x, v_y, 0]; the hydrodynamic terms act on the relative velocity
  nu_r = nu - nu_c, while nu (the state, and what the LiDAR odometry and IMU measure) stays the
  motion over ground. For a constant, irrotational current Fossen's Property 8.1 gives
  M_RB nu_dot + C_RB(nu) nu = M_RB nu_r_dot + C_RB(nu_r) nu_r, so the whole model can be written in
  nu_r without knowing the split of M into rigid-body and added mass:
      M nu_r_dot + C(nu_r) nu_r + D_lin nu_r + D_quad(nu_r) nu_r = tau,
      nu_r_dot = nu_dot - nu_c_dot,   nu_c_dot = [r v_c, -r u_c, 0]   (the current turning in body axes).
  An environment's current changes slowly (minutes) and in steps between periods: the force of
  the water's own acceleration, M R^T dv_c/dt (Froude-Krylov and added mass), is left out.
  C is the controllers' C(nu) (eq. CoriolisMaxtrix) generalised to a symmetric M (Fossen 2011,
  eq. 6.43, three degrees of freedom): with p = M nu, C(nu) nu = [-p_2 r, p_1 r, p_2 u - p_1 v]; it
  is the controllers' form for a diagonal M and includes the Munk moment (m22 - m11) u_r v_r.
* A per-module manufacturing spread of mass and drag (composite model): module i's m11, m22, m33
  times k_m,i and its drag terms (linear and quadratic) times k_d,i, k ~ N(1, spread) clipped to
  [0.5, 1.5], from a generator of its own, ``np.random.default_rng([seed, 1])`` (SeedSequence
  entropy [seed, 1], independent of the noise generator default_rng(seed), which therefore draws
  the same noise with and without spread), drawn as an (N, 2) array [k_m,i, k_d,i] row by row. The
  sum M = sum_i k_m,i H_i^T M_1 H_i is then a full symmetric matrix: the true centre of mass moves
  off the layout's centre by sum_i (k_m,i - 1) m r_i / sum_i k_m,i m, and the state stays at the
  layout's centre (the controllers' centre of mass). With the paper's model, which knows no
  modules, the spread scales its mass terms by mean(k_m) and its drag terms by mean(k_d).

``write_scaled_module_params`` writes a module file with scaled mass and drag, for the robustness
benchmark's ``--set plant.module_params_file=FILE``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
import yaml

from roboat_model.errors import ConfigError, as_non_negative, as_positive
from roboat_model.params import ModuleParams, default_module_params_path, module_params_from_mapping, read_module_file
from roboat_model.vessel import Dof3Model

from roboat_sim.environment import describe_environment

if TYPE_CHECKING:
    from roboat_sim.plant_config import PlantConfig

# The optional truth keys of a module parameter file, and their units.
QUADRATIC_KEYS = ("x_uu_ns2_per_m2", "y_vv_ns2_per_m2", "n_rr_nms2_per_rad2")
SPREAD_CLIP = (0.5, 1.5)
_MASS_KEYS = ("mass_kg", "m11_kg", "m22_kg", "m33_kgm2")  # mass_kg: the rigid part of m11, m22
_DRAG_KEYS = ("x_u_ns_per_m", "y_v_ns_per_m", "n_r_nms_per_rad") + QUADRATIC_KEYS


@dataclass(frozen=True)
class QuadraticDrag:
    """A module's quadratic drag coefficients: tau = -[x_uu |u| u, y_vv |v| v, n_rr |r| r]."""

    x_uu: float = 0.0  # X_|u|u [N s^2/m^2]
    y_vv: float = 0.0  # Y_|v|v [N s^2/m^2]
    n_rr: float = 0.0  # N_|r|r [N m s^2/rad^2]

    @property
    def active(self) -> bool:
        return self.x_uu > 0.0 or self.y_vv > 0.0 or self.n_rr > 0.0

    def as_array(self) -> np.ndarray:
        return np.array([self.x_uu, self.y_vv, self.n_rr])


# -- the plant's module parameter file -------------------------------------------------------------
def _read_yaml(path: Path) -> dict[str, Any]:
    data = read_module_file(path)
    if not isinstance(data, Mapping):
        raise ConfigError(str(path), f"expected a mapping of parameters, got {type(data).__name__}")
    return dict(data)


def truth_module_from_mapping(data: Mapping[str, Any], source: str = "module") -> tuple[ModuleParams, QuadraticDrag]:
    """The controllers' ModuleParams from the usual keys, the quadratic drag from the optional ones."""
    rest = {k: v for k, v in data.items() if k not in QUADRATIC_KEYS}
    quad = [as_non_negative(data.get(k, 0.0), f"module.{k}") for k in QUADRATIC_KEYS]
    return module_params_from_mapping(rest, source), QuadraticDrag(*quad)


def load_truth_module(path: str | Path | None = None) -> tuple[ModuleParams, QuadraticDrag]:
    """A module parameter file with the plant's optional quadratic drag keys (default: the
    installed ``module.yaml``, which has none). Errors name ``module_params_file`` or the key."""
    path = Path(path) if path else default_module_params_path()
    return truth_module_from_mapping(_read_yaml(path), str(path))


def write_scaled_module_params(path_in: str | Path | None, path_out: str | Path, mass_scale: float,
                               drag_scale: float) -> Path:
    """Write a copy of the module file ``path_in`` ('' or None = the installed one) with the mass
    terms (m11, m22, m33 and the rigid mass_kg, which bounds m11 and m22 from below) times
    ``mass_scale`` and the drag terms (linear, and quadratic where given) times ``drag_scale``:
    a plant whose hulls are heavier or draggier than the controllers' model
    (``--set plant.module_params_file=<path_out>``). Returns ``path_out``."""
    mass_scale = as_positive(mass_scale, "mass_scale")
    drag_scale = as_positive(drag_scale, "drag_scale")
    source = Path(path_in) if path_in else default_module_params_path()
    data = _read_yaml(source)
    truth_module_from_mapping(data, str(source))  # refuse a bad input before writing anything
    out = {k: float(v) * (mass_scale if k in _MASS_KEYS else drag_scale if k in _DRAG_KEYS else 1.0)
           for k, v in data.items()}
    truth_module_from_mapping(out, str(path_out))
    path_out = Path(path_out)
    header = (f"# {source} with the mass terms x {mass_scale:g} and the drag terms x {drag_scale:g}\n"
              "# (roboat_sim.truth_model.write_scaled_module_params). Units as in module.yaml.\n")
    path_out.write_text(header + yaml.safe_dump(out, sort_keys=False))
    return path_out


# -- the dynamics ----------------------------------------------------------------------------------
def spread_factors(seed: int, robots: int, spread: float) -> np.ndarray:
    """(N, 2) [k_m, k_d] per module: N(1, spread) clipped to SPREAD_CLIP, from default_rng([seed, 1])."""
    z = np.random.default_rng([seed, 1]).standard_normal((robots, 2))
    return np.clip(1.0 + spread * z, *SPREAD_CLIP)


def _parallel_axis_sum(diag: np.ndarray, offsets: np.ndarray, factors: np.ndarray) -> np.ndarray:
    """sum_i k_i H_i^T diag(d) H_i with H_i = [[1, 0, -ry], [0, 1, rx], [0, 0, 1]]."""
    d1, d2, d3 = diag
    rx, ry = offsets[:, 0], offsets[:, 1]
    k = factors
    return np.array([
        [d1 * k.sum(), 0.0, -d1 * np.sum(k * ry)],
        [0.0, d2 * k.sum(), d2 * np.sum(k * rx)],
        [-d1 * np.sum(k * ry), d2 * np.sum(k * rx), np.sum(k * (d1 * ry * ry + d2 * rx * rx + d3))],
    ])


@dataclass(frozen=True)
class TruthDynamics:
    """M nu_r_dot + C(nu_r) nu_r + D_lin nu_r + sum_j H_j^T D_quad,j |H_j nu_r| H_j nu_r = tau
    (module docstring), with eta_dot = R(psi) nu over ground."""

    mass: np.ndarray  # (3, 3) symmetric M [kg, kg m, kg m^2]
    damping: np.ndarray  # (3, 3) linear D_lin [N s/m, N s, N m s/rad]
    quad_offsets: np.ndarray  # (K, 2) where each quadratic drag element sits, body axes [m]
    quad_coeffs: np.ndarray  # (K, 3) its [X_|u|u, Y_|v|v, N_|r|r]
    current_mps: np.ndarray  # (2,) [v_x, v_y] in map [m/s]

    def __post_init__(self) -> None:
        object.__setattr__(self, "_mass_inv", np.linalg.inv(self.mass))

    def with_current(self, current_mps: np.ndarray) -> "TruthDynamics":
        """The same hull in another current (an environment's, updated once per control period)."""
        return replace(self, current_mps=np.asarray(current_mps, dtype=float))

    def _current_body(self, psi: float) -> tuple[float, float]:
        c, s = math.cos(psi), math.sin(psi)
        vx, vy = self.current_mps
        return vx * c + vy * s, -vx * s + vy * c

    def _hydro(self, nu_r: np.ndarray) -> np.ndarray:
        """C(nu_r) nu_r + D_lin nu_r + the quadratic drag, as a force [N, N, N m]."""
        u, v, r = nu_r
        p = self.mass @ nu_r
        force = np.array([-p[1] * r, p[0] * r, p[1] * u - p[0] * v]) + self.damping @ nu_r
        if self.quad_coeffs.size:
            rx, ry = self.quad_offsets[:, 0], self.quad_offsets[:, 1]
            w = np.column_stack([u - r * ry, v + r * rx, np.full(rx.shape, r)])
            f = self.quad_coeffs * np.abs(w) * w
            force += np.array([f[:, 0].sum(), f[:, 1].sum(), np.sum(rx * f[:, 1] - ry * f[:, 0] + f[:, 2])])
        return force

    def _hydro_jacobian(self, nu_r: np.ndarray) -> np.ndarray:
        u, v, r = nu_r
        m = self.mass
        p = m @ nu_r
        jac = np.array([
            [-r * m[1, 0], -r * m[1, 1], -r * m[1, 2] - p[1]],
            [r * m[0, 0], r * m[0, 1], r * m[0, 2] + p[0]],
            [u * m[1, 0] + p[1] - v * m[0, 0], u * m[1, 1] - v * m[0, 1] - p[0], u * m[1, 2] - v * m[0, 2]],
        ]) + self.damping
        if self.quad_coeffs.size:
            rx, ry = self.quad_offsets[:, 0], self.quad_offsets[:, 1]
            w = np.column_stack([u - r * ry, v + r * rx, np.full(rx.shape, r)])
            g = 2.0 * self.quad_coeffs * np.abs(w)  # d(c |w| w)/dw
            g1, g2, g3 = g[:, 0], g[:, 1], g[:, 2]
            jac += np.array([
                [g1.sum(), 0.0, -np.sum(g1 * ry)],
                [0.0, g2.sum(), np.sum(g2 * rx)],
                [-np.sum(g1 * ry), np.sum(g2 * rx), np.sum(g1 * ry * ry + g2 * rx * rx + g3)],
            ])
        return jac

    def relative_velocity(self, q: np.ndarray) -> np.ndarray:
        """nu_r = nu - R(psi)^T [v_x, v_y, 0] [m/s, m/s, rad/s]."""
        u_c, v_c = self._current_body(q[2])
        return np.array([q[3] - u_c, q[4] - v_c, q[5]])

    def nu_dot(self, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The acceleration over ground [m/s^2, m/s^2, rad/s^2] (what an accelerometer senses)."""
        u_c, v_c = self._current_body(q[2])
        nu_r = np.array([q[3] - u_c, q[4] - v_c, q[5]])
        r = q[5]
        return np.array([r * v_c, -r * u_c, 0.0]) + self._mass_inv @ (np.asarray(tau) - self._hydro(nu_r))

    def state_derivative(self, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
        psi, u, v, r = q[2], q[3], q[4], q[5]
        c, s = math.cos(psi), math.sin(psi)
        d_nu = self.nu_dot(q, tau)
        return np.array([u * c - v * s, u * s + v * c, r, d_nu[0], d_nu[1], d_nu[2]])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """d q_dot / d q with the wrench held, current's rotation with psi included."""
        psi, u, v, r = q[2], q[3], q[4], q[5]
        c, s = math.cos(psi), math.sin(psi)
        u_c, v_c = self._current_body(psi)
        nu_r = np.array([u - u_c, v - v_c, r])
        mj = self._mass_inv @ self._hydro_jacobian(nu_r)  # M^-1 d(hydro)/d nu_r
        jac = np.zeros((6, 6))
        jac[0, 2], jac[0, 3], jac[0, 4] = -u * s - v * c, c, -s
        jac[1, 2], jac[1, 3], jac[1, 4] = u * c - v * s, s, c
        jac[2, 5] = 1.0
        jac[3:, 3:] = -mj
        jac[3:, 5] += (v_c, -u_c, 0.0)  # d nu_c_dot / d r
        # d nu_c / d psi = [v_c, -u_c, 0]; nu_r moves the other way
        jac[3:, 2] = np.array([-r * u_c, -r * v_c, 0.0]) + mj @ np.array([v_c, -u_c, 0.0])
        return jac


def truth_dynamics(cfg: "PlantConfig", model: Dof3Model, offsets: np.ndarray) -> TruthDynamics | None:
    """The plant's truth beyond ``model`` (the controllers' form of the structure the plant
    integrates), or None when there is none: then the plant integrates ``model`` itself."""
    quad = cfg.quadratic_drag
    current = np.array(cfg.current_mps, dtype=float)
    spread = cfg.module_spread
    if not quad.active and not np.any(current) and spread == 0.0 and cfg.environment.current is None:
        return None
    n = cfg.robots
    factors = spread_factors(cfg.seed, n, spread) if spread > 0.0 else np.ones((n, 2))
    mass_diag = np.array([model.m11, model.m22, model.m33])
    drag_diag = np.array([model.d11, model.d22, model.d33])
    if cfg.structure_model == "composite":
        one = cfg.module
        if spread > 0.0:
            mass = _parallel_axis_sum(np.array([one.m11_kg, one.m22_kg, one.m33_kgm2]), offsets, factors[:, 0])
            damping = _parallel_axis_sum(
                np.array([one.x_u_ns_per_m, one.y_v_ns_per_m, one.n_r_nms_per_rad]), offsets, factors[:, 1])
        else:
            mass, damping = np.diag(mass_diag), np.diag(drag_diag)
        quad_offsets = np.asarray(offsets, dtype=float)
        quad_coeffs = factors[:, 1:2] * quad.as_array()
    else:
        k_m, k_d = factors.mean(axis=0)
        mass, damping = np.diag(k_m * mass_diag), np.diag(k_d * drag_diag)
        dims = cfg.layout.dims(cfg.module)
        l, w = dims.length_m / cfg.module.length_a_m, dims.width_m / cfg.module.width_b_m  # noqa: E741
        quad_offsets = np.zeros((1, 2))
        quad_coeffs = k_d * quad.as_array()[None, :] * np.array([l, w, l**3])
    if not quad.active:
        quad_offsets, quad_coeffs = np.zeros((0, 2)), np.zeros((0, 3))
    return TruthDynamics(mass, damping, quad_offsets, quad_coeffs, current)


def describe_truth(cfg: "PlantConfig") -> str:
    """One line for the plant's start-up log: what the truth adds to the controllers' model."""
    parts = []
    q = cfg.quadratic_drag
    if q.active:
        parts.append(f"quadratic drag X_|u|u {q.x_uu:g}, Y_|v|v {q.y_vv:g}, N_|r|r {q.n_rr:g}")
    if any(cfg.current_mps):
        parts.append(f"current [{cfg.current_mps[0]:g}, {cfg.current_mps[1]:g}] m/s")
    if cfg.module_spread > 0.0:
        parts.append(f"module spread {cfg.module_spread:g}"
                     + (" (mean factors on the paper's model)" if cfg.structure_model != "composite" else ""))
    if cfg.environment.active:
        parts.append(describe_environment(cfg.environment))
    return "truth: " + ("; ".join(parts) if parts else "the controllers' model")
