"""The environment presets: water current, wind and waves on the structure (pure, no rclpy).

Entry points:

* ``ENVIRONMENTS`` - the named presets (``none``, ``calm``, ``harbour``, ``canal``): data, one place.
* ``exposure(module, layout)`` - what wind and waves see of the structure (areas, the modules' boxes).
* ``EnvironmentState(env, exposure, seed, channel)`` - the seeded state; ``period(t_s, span_s, q)``
  gives one control period's :class:`EnvironmentPeriod`: the current at the structure [m/s, map],
  the wind at 10 m [m/s, map] and the wrench on the structure, ``wrench(s)`` at s seconds into the
  period and ``mean_wrench()`` over it (body axes at the centre of mass, Fossen's tau_env [N, N, N m]).
* ``Channel`` / ``channel_from_banks`` - a canal's centreline, for the canal's current field.

Notation: Fossen (2011), eta = [x, y, psi] in map (ENU), nu = [u, v, r] in body axes. Every
direction here is the direction a flow goes TOWARD, counter-clockwise from the map's x axis, the
same convention for the current, the wind and the waves.

What each part implements (physical basis and units: docs/model.md, "The environment"):

* Current (Fossen 2011, ch. 8): speed and direction as bounded first-order Gauss-Markov processes
  about the preset's mean (``GaussMarkov``: the exact discretisation, clipped to
  +-3 sigma); in a channel the current follows the centreline, with the turbulent 1/7 power law
  across it, U(n) = U (1 - |n| / h)^(1/7) (n the distance from the centreline, h the half width),
  faster in the middle. It enters the truth plant through the relative velocity nu_r = nu - nu_c
  (roboat_sim.truth_model), evaluated at the centre of mass at the period's start and held.
* Wind (Fossen 2011, ch. 8, with his coefficients for a hull of homogeneous shape):
  tau_wind = 1/2 rho_air V_rw^2 [C_X cos(g) A_F, C_Y sin(g) A_L, -C_N sin(2 g) A_L L], V_rw and g
  the speed and direction of the air relative to the hull in body axes; the wind at the hull's
  height from the 10 m wind by the log profile over water; gusts and direction as Gauss-Markov
  processes with the time constant L_u / U10 of the near-surface turbulence's length scale.
* Waves: a JONSWAP spectrum whose Hs and peak frequency are the fetch-limited laws' for the
  preset's wind and fetch (Hasselmann et al. 1973), a handful of seeded components (frequency
  jittered in its bin, direction with the wind's plus a seeded spread, phase uniform), deep-water
  dispersion omega^2 = g k. First-order force on each module: the Froude-Krylov force of the wave's
  pressure integrated over the module's submerged box, exact for a box, times the inertia
  coefficient 1 + added mass / mass of the module's model (the long-wave diffraction, a
  simplification); the structure's wrench is the modules' forces at their offsets. The phases use
  the module positions at the period's start and advance within the period at the encounter
  frequency omega - k . V.

Random stream: one ``np.random.default_rng([seed, 2])``, apart from the noise's default_rng(seed)
and the module spread's [seed, 1], so an environment changes neither. Draws: at construction the
wave components (frequencies, directions, phases), then the processes' initial values (stationary);
per period, after the period is evaluated, one standard normal per process in the order gust speed,
wind direction, current speed, current direction (only the processes the preset has).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from roboat_model.errors import ConfigError

if TYPE_CHECKING:
    from roboat_model.layout import Layout
    from roboat_model.params import ModuleParams

RHO_WATER_KGPM3 = 1000.0  # fresh water (the pool, Amsterdam's canals)
RHO_AIR_KGPM3 = 1.225  # ISA sea level
GRAVITY_MPS2 = 9.81
WIND_REFERENCE_HEIGHT_M = 10.0  # the meteorological wind speed U10 is given at 10 m
SEA_ROUGHNESS_M = 2e-4  # z0 over short wind waves (Charnock's relation at light winds)
TURBULENCE_LENGTH_M = 100.0  # L_u near the surface over water (ESDU-type, z ~ 10 m)
GM_BOUND_STD = 3.0  # a Gauss-Markov state is clipped to +-3 sigma ("bounded random walk")
# the wind's force coefficients of a low, box-shaped hull: C_X, C_Y of the order of a surface-
# mounted block's drag (about 1), C_N Fossen's mid-range for a homogeneous hull (0.05-0.20)
WIND_CX, WIND_CY, WIND_CN = 1.0, 1.0, 0.1
JONSWAP_GAMMA = 3.3


# -- the presets (data) ----------------------------------------------------------------------------
@dataclass(frozen=True)
class CurrentSpec:
    speed_mps: float  # mean speed (at the channel's centreline in a channel)
    direction_rad: float  # toward, in map; in a channel relative to the centreline's direction (0 = along it)
    speed_std_mps: float  # Gauss-Markov 1 sigma of the speed
    direction_std_rad: float  # Gauss-Markov 1 sigma of the direction
    time_constant_s: float  # both processes'


@dataclass(frozen=True)
class WindSpec:
    u10_mps: float  # mean wind speed at 10 m
    direction_rad: float  # toward, in map
    gust_std_mps: float  # Gauss-Markov 1 sigma of the speed at 10 m (turbulence intensity x U10)
    direction_std_rad: float  # Gauss-Markov 1 sigma of the direction

    @property
    def time_constant_s(self) -> float:
        """The gusts' correlation time: the turbulence's length scale swept past at U10."""
        return TURBULENCE_LENGTH_M / max(self.u10_mps, 0.5)


@dataclass(frozen=True)
class WaveSpec:
    fetch_m: float  # the distance the wind blows over water: with U10 it sets Hs and Tp
    spread_std_rad: float  # components' directions about the wind's (1 sigma)
    components: int = 15


@dataclass(frozen=True)
class Environment:
    name: str
    description: str
    current: CurrentSpec | None = None
    wind: WindSpec | None = None
    waves: WaveSpec | None = None  # needs wind (the sea is the wind's)

    @property
    def active(self) -> bool:
        return self.current is not None or self.wind is not None


_DEG = math.pi / 180.0
ENVIRONMENTS: dict[str, Environment] = {e.name: e for e in (
    Environment("none", "calm water, no wind, no current: the plant of the controllers' model (bit-identical)"),
    Environment(
        "calm", "nearly nothing: light air (U10 1 m/s, Beaufort 1), ripples from a 200 m fetch, a 0.01 m/s drift",
        current=CurrentSpec(0.01, 30 * _DEG, 0.005, 30 * _DEG, 300.0),
        wind=WindSpec(1.0, 120 * _DEG, 0.1, 10 * _DEG),
        waves=WaveSpec(fetch_m=200.0, spread_std_rad=30 * _DEG),
    ),
    Environment(
        "harbour", "a light breeze (U10 3 m/s, Beaufort 2) gusting at 20 % intensity, its chop over a 1 km "
        "harbour basin (Hs about 5 cm, Tp 0.9 s), a weak varying current (0.05 m/s)",
        current=CurrentSpec(0.05, 60 * _DEG, 0.02, 30 * _DEG, 120.0),
        wind=WindSpec(3.0, 120 * _DEG, 0.6, 15 * _DEG),
        waves=WaveSpec(fetch_m=1000.0, spread_std_rad=30 * _DEG),
    ),
    Environment(
        "canal", "a canal's current against the structure (0.1 m/s at the centreline, 1/7 power law across "
        "the canal) and a light wind across it (U10 2 m/s) with ripples over a 100 m fetch",
        current=CurrentSpec(0.10, math.pi, 0.01, 0.0, 300.0),
        wind=WindSpec(2.0, 90 * _DEG, 0.4, 15 * _DEG),
        waves=WaveSpec(fetch_m=100.0, spread_std_rad=30 * _DEG),
    ),
)}
DEFAULT_ENVIRONMENT = "none"


def get_environment(name: str, field: str = "environment") -> Environment:
    if name not in ENVIRONMENTS:
        raise ConfigError(field, f"unknown preset {name!r} (presets: {', '.join(ENVIRONMENTS)})")
    return ENVIRONMENTS[name]


# -- the structure as wind and waves see it --------------------------------------------------------
@dataclass(frozen=True)
class Exposure:
    frontal_area_m2: float  # A_F: the structure's width x the freeboard (seen along x)
    lateral_area_m2: float  # A_L: its length x the freeboard (seen along y)
    length_m: float  # L_oa, the wind moment's arm
    freeboard_m: float
    offsets: np.ndarray  # (N, 2) module centres about the centre of mass, body axes [m]
    module_length_m: float
    module_width_m: float
    draft_m: float
    inertia_coeff: np.ndarray  # (3,) C_M = 1 + added mass / mass per axis X, Y, N

    @property
    def wind_height_m(self) -> float:
        """The exposed area's centroid above the water."""
        return 0.5 * self.freeboard_m


def exposure(module: "ModuleParams", layout: "Layout") -> Exposure:
    """The boxes of the module model: draft from displacement (mass / (rho a b)), freeboard the
    rest of the hull's height; no superstructure (the module description gives none)."""
    a, b = module.length_a_m, module.width_b_m
    draft = module.mass_kg / (RHO_WATER_KGPM3 * a * b)
    freeboard = max(module.height_m - draft, 0.0)
    dims = layout.dims(module)
    rigid_inertia = module.mass_kg * (a * a + b * b) / 12.0
    coeff = np.array([module.m11_kg / module.mass_kg, module.m22_kg / module.mass_kg,
                      max(module.m33_kgm2 / rigid_inertia, 1.0)])
    return Exposure(dims.width_m * freeboard, dims.length_m * freeboard, dims.length_m, freeboard,
                    np.asarray(layout.offsets(module), dtype=float), a, b, draft, coeff)


# -- wind --------------------------------------------------------------------------------------------
def log_profile_factor(height_m: float) -> float:
    """U(z) / U10 of the neutral log profile over water, ln(z / z0) / ln(10 m / z0)."""
    z = max(height_m, 2.0 * SEA_ROUGHNESS_M)
    return math.log(z / SEA_ROUGHNESS_M) / math.log(WIND_REFERENCE_HEIGHT_M / SEA_ROUGHNESS_M)


def wind_coefficients(gamma_rad: float) -> np.ndarray:
    """[C_X cos g, C_Y sin g, -C_N sin 2g] for the air's direction g relative to the hull (body
    axes, toward): the force goes with the air, and the moment turns a box broadside to the wind
    (its centre of pressure lies toward the windward end)."""
    return np.array([WIND_CX * math.cos(gamma_rad), WIND_CY * math.sin(gamma_rad),
                     -WIND_CN * math.sin(2.0 * gamma_rad)])


def wind_wrench(air_body_mps: np.ndarray, ex: Exposure) -> np.ndarray:
    """tau_wind [N, N, N m] from the air's velocity relative to the hull, body axes, at the hull's height."""
    wx, wy = float(air_body_mps[0]), float(air_body_mps[1])
    q = 0.5 * RHO_AIR_KGPM3 * (wx * wx + wy * wy)
    c = wind_coefficients(math.atan2(wy, wx))
    return q * c * np.array([ex.frontal_area_m2, ex.lateral_area_m2, ex.lateral_area_m2 * ex.length_m])


# -- waves -------------------------------------------------------------------------------------------
def fetch_limited_sea(u10_mps: float, fetch_m: float) -> tuple[float, float]:
    """(Hs [m], omega_p [rad/s]) of a fetch-limited wind sea (JONSWAP, Hasselmann et al. 1973):
    Hs = 1.6e-3 U^2 / g (g F / U^2)^(1/2), omega_p = 22 g / U (g F / U^2)^(-1/3), capped at the fully
    developed (Pierson-Moskowitz) sea, Hs = 0.21 U^2 / g, omega_p = 0.877 g / U."""
    g, u = GRAVITY_MPS2, u10_mps
    x = g * fetch_m / (u * u)
    hs = min(1.6e-3 * u * u / g * math.sqrt(x), 0.21 * u * u / g)
    omega_p = max(22.0 * g / u * x ** (-1.0 / 3.0), 0.877 * g / u)
    return hs, omega_p


def jonswap_shape(omega: np.ndarray, omega_p: float, gamma: float = JONSWAP_GAMMA) -> np.ndarray:
    """The JONSWAP spectrum's shape, omega^-5 exp(-5/4 (omega_p/omega)^4) gamma^r (unscaled)."""
    sigma = np.where(omega <= omega_p, 0.07, 0.09)
    r = np.exp(-((omega - omega_p) ** 2) / (2.0 * sigma ** 2 * omega_p ** 2))
    return omega ** -5.0 * np.exp(-1.25 * (omega_p / omega) ** 4) * gamma ** r


@dataclass(frozen=True)
class WaveComponents:
    amplitude_m: np.ndarray  # (K,) zeta_j
    omega_radps: np.ndarray  # (K,)
    direction_rad: np.ndarray  # (K,) toward, in map
    phase_rad: np.ndarray  # (K,)

    @property
    def wavenumber_per_m(self) -> np.ndarray:
        return self.omega_radps ** 2 / GRAVITY_MPS2

    @property
    def significant_height_m(self) -> float:
        return 4.0 * math.sqrt(float(np.sum(self.amplitude_m ** 2) / 2.0))


def wave_components(hs_m: float, omega_p: float, mean_direction_rad: float, spread_std_rad: float,
                    count: int, rng: np.random.Generator) -> WaveComponents:
    """``count`` components over [0.7, 3] omega_p (equal bins, each frequency drawn in its bin so the
    sea never repeats), zeta_j^2 / 2 = S(omega_j) d omega scaled to the exact Hs."""
    edges = np.linspace(0.7 * omega_p, 3.0 * omega_p, count + 1)
    omega = edges[:-1] + rng.random(count) * np.diff(edges)
    energy = jonswap_shape(omega, omega_p) * np.diff(edges)
    amplitude = np.sqrt(2.0 * energy * (hs_m / 4.0) ** 2 / energy.sum())
    direction = mean_direction_rad + np.clip(spread_std_rad * rng.standard_normal(count), -math.pi / 2, math.pi / 2)
    phase = rng.uniform(0.0, 2.0 * math.pi, count)
    return WaveComponents(amplitude, omega, direction, phase)


def _box_integrals(a: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """S = int e^(-i a x) dx = L sinc(a L / 2) over [-L/2, L/2], and dS/da (int x e^(-i a x) dx = i dS/da)."""
    u = 0.5 * a * length
    small = np.abs(u) < 1e-6
    us = np.where(small, 1.0, u)
    sinc = np.where(small, 1.0, np.sin(us) / us)
    dsinc = np.where(small, -u / 3.0, (np.cos(us) - sinc) / us)
    return length * sinc, length * 0.5 * length * dsinc


def wave_module_force(k_body: np.ndarray, amplitude_m: np.ndarray, ex: Exposure) -> np.ndarray:
    """(K, 3) complex first-order wrench [X, Y, N] on one module box at its own centre per unit phase
    e^(i theta): f = -grad p = i k p integrated over the box, p = rho g zeta e^(k z) e^(i (theta - k . x)),
    times the inertia coefficient."""
    kx, ky = k_body[:, 0], k_body[:, 1]
    k = np.hypot(kx, ky)
    depth = (1.0 - np.exp(-k * ex.draft_m)) / k  # int_{-T}^0 e^(k z) dz
    p = RHO_WATER_KGPM3 * GRAVITY_MPS2 * amplitude_m * depth
    sx, dsx = _box_integrals(kx, ex.module_length_m)
    sy, dsy = _box_integrals(ky, ex.module_width_m)
    fx = 1j * kx * p * sx * sy
    fy = 1j * ky * p * sx * sy
    mz = -p * (ky * dsx * sy - kx * sx * dsy) + 0j  # int (x f_y - y f_x) dV
    return np.column_stack([fx, fy, mz]) * ex.inertia_coeff


def wave_structure_coefficients(waves: WaveComponents, ex: Exposure, eta: np.ndarray) -> np.ndarray:
    """(K, 3) complex C_j: the structure's wave wrench is Re(sum_j C_j e^(i omega_j t)) with the
    modules where they are at ``eta``; C_j carries the phase phi_j - k_j . p_i of each module."""
    psi = float(eta[2])
    c, s = math.cos(psi), math.sin(psi)
    k = waves.wavenumber_per_m
    beta = waves.direction_rad - psi
    k_body = np.column_stack([k * np.cos(beta), k * np.sin(beta)])
    k_map = np.column_stack([k * np.cos(waves.direction_rad), k * np.sin(waves.direction_rad)])
    rx, ry = ex.offsets[:, 0], ex.offsets[:, 1]
    px = eta[0] + c * rx - s * ry
    py = eta[1] + s * rx + c * ry
    phase = np.exp(1j * (waves.phase_rad[:, None] - k_map[:, 0:1] * px[None, :] - k_map[:, 1:2] * py[None, :]))
    f = wave_module_force(k_body, waves.amplitude_m, ex)  # (K, 3) per unit phase
    total = phase.sum(axis=1)
    moment = phase @ rx * f[:, 1] - phase @ ry * f[:, 0]  # sum_i (rx F_y - ry F_x)
    return np.column_stack([f[:, 0] * total, f[:, 1] * total, f[:, 2] * total + moment])


# -- the current's field -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Channel:
    centreline: np.ndarray  # (M, 2) in map [m], M >= 2
    half_width_m: float

    def locate(self, point: np.ndarray) -> tuple[np.ndarray, float]:
        """(the centreline's unit tangent, the signed distance from it, left positive) nearest ``point``."""
        a, b = self.centreline[:-1], self.centreline[1:]
        d = b - a
        length2 = np.maximum(np.sum(d * d, axis=1), 1e-12)
        t = np.clip(np.sum((point - a) * d, axis=1) / length2, 0.0, 1.0)
        nearest = a + t[:, None] * d
        j = int(np.argmin(np.sum((point - nearest) ** 2, axis=1)))
        tangent = d[j] / math.sqrt(length2[j])
        rel = point - nearest[j]
        return tangent, float(tangent[0] * rel[1] - tangent[1] * rel[0])

    def profile(self, lateral_m: float) -> float:
        """U(n) / U at the centreline: the 1/7 power law of turbulent flow from the nearer bank."""
        x = 1.0 - abs(lateral_m) / self.half_width_m
        return x ** (1.0 / 7.0) if x > 0.0 else 0.0


def channel_from_banks(left: np.ndarray, right: np.ndarray) -> Channel | None:
    """Two banks sampled at the same stations (a canal's walls) -> the centreline (their midpoints)
    and half their median distance; None when they are not such a pair."""
    left, right = np.asarray(left, dtype=float), np.asarray(right, dtype=float)
    if left.shape != right.shape or left.ndim != 2 or left.shape[0] < 2 or left.shape[1] != 2:
        return None
    if np.allclose(left[0], left[-1]) or np.allclose(right[0], right[-1]):
        return None  # a closed wall (a pool) is not a bank
    return Channel(0.5 * (left + right), 0.5 * float(np.median(np.linalg.norm(left - right, axis=1))))


# -- the seeded state ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class GaussMarkov:
    """x' = -x / tau + w: exact step x <- a x + std sqrt(1 - a^2) z, a = exp(-dt / tau), clipped."""

    std: float
    time_constant_s: float

    def initial(self, z: float) -> float:
        return float(np.clip(self.std * z, -GM_BOUND_STD * self.std, GM_BOUND_STD * self.std))

    def step(self, x: float, dt_s: float, z: float) -> float:
        a = math.exp(-dt_s / self.time_constant_s)
        x = a * x + self.std * math.sqrt(1.0 - a * a) * z
        return float(np.clip(x, -GM_BOUND_STD * self.std, GM_BOUND_STD * self.std))


def _heading(angle_rad: float) -> np.ndarray:
    return np.array([math.cos(angle_rad), math.sin(angle_rad)])


@dataclass(frozen=True)
class EnvironmentPeriod:
    """What the environment does over one control period starting at ``t_s``."""

    t_s: float
    span_s: float
    current_mps: np.ndarray  # (2,) at the centre of mass, map
    wind_mps: np.ndarray  # (2,) at 10 m, map
    wind_wrench: np.ndarray  # (3,) body axes, held over the period
    wave_coeff: np.ndarray  # (K, 3) complex, at the period's start
    wave_omega: np.ndarray  # (K,) encounter frequencies [rad/s]

    def wrench(self, s: float) -> np.ndarray:
        """tau_env [N, N, N m] at ``s`` seconds into the period."""
        if not self.wave_omega.size:
            return self.wind_wrench
        return self.wind_wrench + np.real(np.exp(1j * self.wave_omega * s) @ self.wave_coeff)

    def mean_wrench(self) -> np.ndarray:
        """tau_env averaged over the period (exact: the waves' mean of e^(i w s) over [0, T])."""
        if not self.wave_omega.size:
            return self.wind_wrench
        x = self.wave_omega * self.span_s
        small = np.abs(x) < 1e-9
        xs = np.where(small, 1.0, x)
        mean = np.where(small, 1.0 + 0j, (np.exp(1j * xs) - 1.0) / (1j * xs))
        return self.wind_wrench + np.real(mean @ self.wave_coeff)


class EnvironmentState:
    """One run's environment: the preset, the structure's exposure and the seeded processes."""

    def __init__(self, env: Environment, ex: Exposure, seed: int, channel: Channel | None = None) -> None:
        self.env, self.exposure, self.channel = env, ex, channel
        self.rng = np.random.default_rng([seed, 2])
        self.waves: WaveComponents | None = None
        if env.waves is not None and env.wind is not None:
            hs, omega_p = fetch_limited_sea(env.wind.u10_mps, env.waves.fetch_m)
            self.waves = wave_components(hs, omega_p, env.wind.direction_rad, env.waves.spread_std_rad,
                                         env.waves.components, self.rng)
        self._processes: list[tuple[str, GaussMarkov]] = []
        if env.wind is not None:
            tc = env.wind.time_constant_s
            self._processes += [("gust", GaussMarkov(env.wind.gust_std_mps, tc)),
                                ("wind_dir", GaussMarkov(env.wind.direction_std_rad, tc))]
        if env.current is not None:
            tc = env.current.time_constant_s
            self._processes += [("current_speed", GaussMarkov(env.current.speed_std_mps, tc)),
                                ("current_dir", GaussMarkov(env.current.direction_std_rad, tc))]
        self.state = {name: gm.initial(self.rng.standard_normal()) for name, gm in self._processes}

    def current_at(self, point: np.ndarray) -> np.ndarray:
        """The current [m/s, map] at ``point`` with the processes' present values."""
        cur = self.env.current
        if cur is None:
            return np.zeros(2)
        speed = max(cur.speed_mps + self.state["current_speed"], 0.0)
        angle = cur.direction_rad + self.state["current_dir"]
        if self.channel is None:
            return speed * _heading(angle)
        tangent, lateral = self.channel.locate(point)
        c, s = math.cos(angle), math.sin(angle)
        direction = np.array([c * tangent[0] - s * tangent[1], s * tangent[0] + c * tangent[1]])
        return speed * self.channel.profile(lateral) * direction

    def wind_at_10m(self) -> np.ndarray:
        wind = self.env.wind
        if wind is None:
            return np.zeros(2)
        speed = max(wind.u10_mps + self.state["gust"], 0.0)
        return speed * _heading(wind.direction_rad + self.state["wind_dir"])

    def period(self, t_s: float, span_s: float, q: np.ndarray) -> EnvironmentPeriod:
        """The period [t_s, t_s + span_s] with the structure at ``q`` = [eta, nu] at its start; then
        the processes move on by ``span_s``."""
        eta, nu = q[0:3], q[3:6]
        psi = float(eta[2])
        c, s = math.cos(psi), math.sin(psi)
        current = self.current_at(np.asarray(eta[0:2], dtype=float))
        wind10 = self.wind_at_10m()
        tau_wind = np.zeros(3)
        if self.env.wind is not None:
            air = wind10 * log_profile_factor(self.exposure.wind_height_m)
            air_body = np.array([c * air[0] + s * air[1], -s * air[0] + c * air[1]]) - nu[0:2]
            tau_wind = wind_wrench(air_body, self.exposure)
        coeff, omega = np.zeros((0, 3), dtype=complex), np.zeros(0)
        if self.waves is not None:
            coeff = wave_structure_coefficients(self.waves, self.exposure, eta)
            coeff = coeff * np.exp(1j * self.waves.omega_radps * t_s)[:, None]
            k = self.waves.wavenumber_per_m
            ground = np.array([c * nu[0] - s * nu[1], s * nu[0] + c * nu[1]])
            omega = self.waves.omega_radps - k * (np.cos(self.waves.direction_rad) * ground[0]
                                                  + np.sin(self.waves.direction_rad) * ground[1])
        if not all(np.all(np.isfinite(x)) for x in (current, wind10, tau_wind, coeff, omega)):
            raise FloatingPointError(f"environment became non-finite at t = {t_s:g} s (structure at {q})")
        out = EnvironmentPeriod(t_s, span_s, current, wind10, tau_wind, coeff, omega)
        for name, gm in self._processes:
            self.state[name] = gm.step(self.state[name], span_s, self.rng.standard_normal())
        return out


def describe_environment(env: Environment) -> str:
    """One line for the plant's start-up log."""
    if not env.active:
        return "environment none"
    parts = [f"environment {env.name}"]
    if env.current is not None:
        parts.append(f"current {env.current.speed_mps:g} m/s")
    if env.wind is not None:
        parts.append(f"wind U10 {env.wind.u10_mps:g} m/s (gusts {env.wind.gust_std_mps:g} m/s)")
        if env.waves is not None:
            hs, omega_p = fetch_limited_sea(env.wind.u10_mps, env.waves.fetch_m)
            parts.append(f"waves Hs {hs:.3f} m, Tp {2 * math.pi / omega_p:.2f} s")
    return ", ".join(parts)
