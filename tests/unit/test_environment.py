"""roboat_sim.environment without ROS: the presets' current, wind and waves, their seeded state,
and the plant core with an environment (none leaves it bit for bit as it was)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from roboat_bringup.scenarios import CANAL_HALF_WIDTH_M, canal_walls
from roboat_model.errors import ConfigError
from roboat_model.layout import parse_layout
from roboat_model.params import load_module_params

from roboat_sim.environment import (
    ENVIRONMENTS, GM_BOUND_STD, RHO_WATER_KGPM3, Channel, Environment, EnvironmentState, GaussMarkov, WindSpec,
    channel_from_banks, exposure, fetch_limited_sea, wave_module_force, wind_coefficients, wind_wrench,
)
from roboat_sim.plant_config import plant_config
from roboat_sim.plant_core import PlantCore

T = 100_000_000
MODULE = load_module_params()


def ex_of(layout: str):
    return exposure(MODULE, parse_layout(layout))


def periods(env: str | Environment, layout: str = "parallel3", seed: int = 1, n: int = 200,
            q=(2.0, 1.2, 0.3, 0.2, 0.05, 0.01), channel: Channel | None = None) -> list:
    env = ENVIRONMENTS[env] if isinstance(env, str) else env
    state = EnvironmentState(env, ex_of(layout), seed, channel)
    return [state.period(k * 0.1, 0.1, np.array(q)) for k in range(n)]


def core(**values) -> PlantCore:
    c = PlantCore(plant_config({"layout": "parallel3", "seed": 3} | values))
    c.start(0)
    return c


def run(c: PlantCore, n: int, thrusts=(2.0, 1.0, 0.5, -0.5)) -> list:
    f = np.broadcast_to(np.asarray(thrusts, dtype=float), (c.robots, 4))
    return [c.step(c.t_ns + T, f) for _ in range(n)]


# -- none, and the random streams ------------------------------------------------------------------
def test_environment_none_is_the_plant_without_one_bit_for_bit():
    """'none' builds no environment and no truth, and a run is the one with the key absent; an
    environment that happens to apply nothing (a wind on a hull with no area, no current, no sea)
    gives the very same bytes through the environment's path, so that path adds the wrench and
    nothing else."""
    def rows(**values) -> bytes:
        c = core(noise_preset="paper", **values)
        out = run(c, 30)
        return np.array([np.concatenate([o.truth.eta, o.truth.nu, o.samples[-1].twist.ravel()]) for o in out]).tobytes()

    plain = core()
    assert plain.environment is None and plain.truth is None
    assert run(plain, 1)[0].environment is None
    assert rows() == rows(environment="none")
    still = Environment("still", "no wind", wind=WindSpec(0.0, 0.0, 0.0, 0.0))
    c = core(noise_preset="paper")
    c.environment = EnvironmentState(still, replace(ex_of("parallel3"), frontal_area_m2=0.0, lateral_area_m2=0.0), 3)
    out = run(c, 30)
    assert np.array([np.concatenate([o.truth.eta, o.truth.nu, o.samples[-1].twist.ravel()]) for o in out]).tobytes() \
        == rows()
    assert all(not np.any(o.environment.mean_wrench()) for o in out)


def test_the_environment_draws_from_its_own_stream_and_leaves_the_noise_alone():
    a, b = core(noise_preset="paper"), core(noise_preset="paper", environment="harbour")
    run(a, 25)
    run(b, 25)
    assert a.rng.bit_generator.state == b.rng.bit_generator.state, "the same noise draws with and without"
    assert not np.allclose(a.q, b.q), "and the harbour moved the structure"


def test_an_environment_is_reproducible_from_its_seed_and_another_seed_differs():
    def record(seed: int) -> bytes:
        return b"".join(np.concatenate([p.current_mps, p.wind_mps, p.mean_wrench(), p.wrench(0.05)]).tobytes()
                        for p in periods("harbour", seed=seed))

    assert record(4) == record(4)
    assert record(4) != record(5)


# -- the presets' magnitudes -------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["calm", "harbour", "canal"])
def test_every_preset_stays_within_its_stated_bounds(name):
    env = ENVIRONMENTS[name]
    out = periods(name, n=3000)
    wind = np.array([np.hypot(*p.wind_mps) for p in out])
    current = np.array([np.hypot(*p.current_mps) for p in out])
    bound = GM_BOUND_STD + 1e-9
    assert np.all(wind <= env.wind.u10_mps + bound * env.wind.gust_std_mps)
    assert np.all(wind >= max(env.wind.u10_mps - bound * env.wind.gust_std_mps, 0.0))
    assert np.all(current <= env.current.speed_mps + bound * env.current.speed_std_mps)
    wrench = np.array([p.mean_wrench() for p in out])
    assert np.all(np.isfinite(wrench))
    hs, omega_p = fetch_limited_sea(env.wind.u10_mps, env.waves.fetch_m)
    assert EnvironmentState(env, ex_of("parallel3"), 1).waves.significant_height_m == pytest.approx(hs, rel=1e-9)
    if name == "harbour":  # a small chop: a few centimetres, about a second
        assert 0.03 < hs < 0.08 and 0.7 < 2 * math.pi / omega_p < 1.2
    else:  # ripples
        assert hs < 0.02
    if name == "calm":  # nearly nothing: below a tenth of one thruster's force
        assert np.all(current < 0.03) and np.max(np.abs(wrench[:, :2])) < 0.6


def test_the_bounded_gauss_markov_process_has_its_sigma_time_constant_and_bound():
    gm = GaussMarkov(0.5, 2.0)
    rng = np.random.default_rng(7)
    x, xs = gm.initial(rng.standard_normal()), []
    for _ in range(100_000):
        x = gm.step(x, 0.1, rng.standard_normal())
        xs.append(x)
    xs = np.array(xs)
    assert np.all(np.abs(xs) <= GM_BOUND_STD * 0.5)
    assert xs.std() == pytest.approx(0.5, rel=0.05)
    lag = round(2.0 / 0.1)  # the autocorrelation at one time constant is 1/e
    assert np.corrcoef(xs[:-lag], xs[lag:])[0, 1] == pytest.approx(math.exp(-1.0), abs=0.05)


def test_the_fetch_law_is_capped_by_the_fully_developed_sea():
    hs, omega_p = fetch_limited_sea(10.0, 1e5)
    assert hs == pytest.approx(1.6e-3 * 100 / 9.81 * math.sqrt(9.81 * 1e5 / 100))
    assert fetch_limited_sea(10.0, 1e9) == pytest.approx((0.21 * 100 / 9.81, 0.877 * 9.81 / 10.0))
    assert fetch_limited_sea(3.0, 2000.0)[0] > fetch_limited_sea(3.0, 1000.0)[0] > fetch_limited_sea(2.0, 1000.0)[0]


# -- wind ----------------------------------------------------------------------------------------------
def test_the_wind_coefficients_are_symmetric_and_turn_a_box_broadside():
    for g in np.linspace(-math.pi, math.pi, 37):
        c, mirror, reverse = wind_coefficients(g), wind_coefficients(-g), wind_coefficients(math.pi - g)
        assert mirror == pytest.approx(c * [1, -1, -1], abs=1e-12), "port and starboard"
        assert reverse == pytest.approx(c * [-1, 1, -1], abs=1e-12), "bow and stern (a box's ends are alike)"
    ex = ex_of("parallel3")
    head = wind_wrench(np.array([-2.0, 0.0]), ex)
    assert head[0] == pytest.approx(-0.5 * 1.225 * 4.0 * ex.frontal_area_m2) and head[1:] == pytest.approx([0, 0])
    beam = wind_wrench(np.array([0.0, 2.0]), ex)
    assert beam[1] == pytest.approx(0.5 * 1.225 * 4.0 * ex.lateral_area_m2) and beam[0] == pytest.approx(0.0)
    # air toward +x+y (from aft-starboard): the box turns clockwise until it lies across the wind
    assert wind_wrench(np.array([1.0, 1.0]), ex)[2] < 0.0


def test_the_exposure_is_the_modules_boxes():
    ex = ex_of("parallel3")
    draft = MODULE.mass_kg / (RHO_WATER_KGPM3 * MODULE.length_a_m * MODULE.width_b_m)
    assert ex.draft_m == pytest.approx(draft)
    assert ex.frontal_area_m2 == pytest.approx(3 * MODULE.width_b_m * (MODULE.height_m - draft))
    assert ex.lateral_area_m2 == pytest.approx(MODULE.length_a_m * (MODULE.height_m - draft))
    assert ex.inertia_coeff[0] == pytest.approx(MODULE.m11_kg / MODULE.mass_kg)


# -- waves ---------------------------------------------------------------------------------------------
def test_a_long_wave_pushes_a_module_with_its_mass_times_the_waters_acceleration():
    """kL -> 0: the Froude-Krylov force is rho V omega^2 zeta (the water's acceleration), times C_M."""
    ex = ex_of("single")
    k, zeta = 1e-3, 0.1
    f = wave_module_force(np.array([[k, 0.0]]), np.array([zeta]), ex)[0]
    omega2 = 9.81 * k
    volume = MODULE.length_a_m * MODULE.width_b_m * ex.draft_m
    assert abs(f[0]) == pytest.approx(ex.inertia_coeff[0] * RHO_WATER_KGPM3 * volume * omega2 * zeta, rel=1e-3)
    assert abs(f[1]) == pytest.approx(0.0) and abs(f[2]) == pytest.approx(0.0, abs=1e-9)
    # a wave as long as the module gives no surge force (the pressure is equal at both ends)
    k_full = 2 * math.pi / MODULE.length_a_m
    assert abs(wave_module_force(np.array([[k_full, 0.0]]), np.array([zeta]), ex)[0, 0]) < 1e-9


def test_waves_along_a_symmetric_structure_neither_sway_nor_turn_it():
    ahead = Environment("ahead", "", wind=WindSpec(3.0, 0.0, 0.0, 0.0),
                        waves=ENVIRONMENTS["harbour"].waves.__class__(fetch_m=1000.0, spread_std_rad=0.0))
    out = periods(ahead, q=(2.0, 1.2, 0.0, 0.0, 0.0, 0.0))
    w = np.array([p.wrench(0.03) for p in out])
    assert np.std(w[:, 0]) > 0.5, "the waves surge it"
    assert np.max(np.abs(w[:, 1])) < 1e-9 and np.max(np.abs(w[:, 2])) < 1e-9


def test_the_mean_wrench_is_the_periods_average():
    p = periods("harbour", n=5)[-1]
    s = np.linspace(0.0, 0.1, 20001)
    numeric = np.trapezoid(np.array([p.wrench(x) for x in s]), s, axis=0) / 0.1
    assert p.mean_wrench() == pytest.approx(numeric, abs=1e-6)


# -- the canal's current -------------------------------------------------------------------------------
def test_the_canal_current_follows_the_centreline_faster_in_the_middle():
    channel = channel_from_banks(*canal_walls())
    assert channel.half_width_m == pytest.approx(CANAL_HALF_WIDTH_M, rel=1e-3)
    state = EnvironmentState(ENVIRONMENTS["canal"], ex_of("canal65"), 1, channel)
    middle, off, outside = (state.current_at(np.array(p)) for p in ([10.0, 0.0], [10.0, 2.5], [10.0, 4.0]))
    assert middle[0] < 0.0 and abs(middle[1]) < 1e-3 * abs(middle[0]), "upstream along the first straight"
    assert np.hypot(*off) < np.hypot(*middle) and not np.any(outside)
    after_bend = state.current_at(np.array([38.0, 20.0]))  # the second straight goes along +y
    assert after_bend[1] < 0.0 and abs(after_bend[0]) < 1e-3 * abs(after_bend[1])
    pool = (0.0, 0.0), (12.0, 0.0), (12.0, 6.0), (0.0, 6.0), (0.0, 0.0)
    assert channel_from_banks(pool, pool) is None


def test_an_unpowered_structure_drifts_with_the_current():
    """Only the canal's current (no wind, no sea): the structure's velocity over ground becomes the water's."""
    c = core(environment="canal", noise_preset="none", layout="series3")
    c.environment = EnvironmentState(Environment("drift", "", current=ENVIRONMENTS["canal"].current), c.environment.exposure, 3)
    out = run(c, 900, thrusts=(0.0, 0.0, 0.0, 0.0))
    psi = out[-1].truth.eta[2]
    u, v = out[-1].truth.nu[0:2]
    ground = np.array([u * math.cos(psi) - v * math.sin(psi), u * math.sin(psi) + v * math.cos(psi)])
    assert ground == pytest.approx(out[-1].environment.current_mps, abs=2e-3)
    assert np.hypot(*ground) > 0.07


# -- configuration -------------------------------------------------------------------------------------
def test_a_bad_environment_setting_is_refused_naming_the_field():
    with pytest.raises(ConfigError, match=r"plant\.environment"):
        plant_config({"environment": "storm"})
    with pytest.raises(ConfigError, match=r"plant\.current_mps: must be \[0, 0\] with environment 'harbour'"):
        plant_config({"environment": "harbour", "current_mps": [0.1, 0.0]})
    assert plant_config({"environment": "none", "current_mps": [0.1, 0.0]}).current_mps == (0.1, 0.0)
    with pytest.raises(ConfigError, match=r"plant\.channel_centreline_m"):
        plant_config({"channel_centreline_m": [0.0, 1.0, 2.0], "channel_half_width_m": 1.0})
    with pytest.raises(ConfigError, match=r"plant\.channel_half_width_m"):
        plant_config({"channel_centreline_m": [0.0, 0.0, 2.0, 0.0]})
