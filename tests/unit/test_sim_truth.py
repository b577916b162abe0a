"""roboat_sim.truth_model without ROS: the truth plant beyond the controllers' model (quadratic
drag, a water current, a per-module spread), its Jacobian, its reduction to the controllers'
model, and the scaled module files for the robustness benchmark."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from roboat_model.errors import ConfigError
from roboat_model.params import load_module_params
from roboat_model.paths import package_config
from roboat_model.vessel import state_derivative, state_jacobian

from roboat_sim.plant_config import plant_config
from roboat_sim.plant_core import PlantCore
from roboat_sim.plant_diagnostics import ClockStats, clock_status
from roboat_sim.sensor_models import ImuSample, OdomSample, imu_sample, odom_sample
from roboat_sim.truth_model import (
    TruthDynamics, describe_truth, load_truth_module, spread_factors, write_scaled_module_params,
)

T = 100_000_000
EXAMPLE = package_config("roboat_sim", "module_truth_example.yaml")


def make(**values) -> PlantCore:
    core = PlantCore(plant_config({"noise_preset": "none"} | values))
    core.start(0)
    return core


def run(core: PlantCore, periods: int, thrusts) -> list:
    f = np.broadcast_to(np.asarray(thrusts, dtype=float), (core.robots, 4))
    return [core.step(core.t_ns + T, f) for _ in range(periods)]


def quadratic_file(tmp_path, **quad) -> str:
    """module.yaml with the given quadratic drag keys added."""
    data = load_module_params().as_dict() | quad
    path = tmp_path / "truth.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def central_jacobian(f, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    jac = np.empty((6, 6))
    for k in range(6):
        e = np.zeros(6)
        e[k] = h
        jac[:, k] = (f(q + e) - f(q - e)) / (2 * h)
    return jac


# -- off by default -------------------------------------------------------------------------------
def test_defaults_have_no_truth_and_explicit_zeros_are_bit_identical(tmp_path):
    assert make().truth is None, "default: the plant integrates the controllers' model itself"
    zeros = dict(current_mps=[0.0, 0.0], module_spread=0.0,
                 module_params_file=quadratic_file(tmp_path, x_uu_ns2_per_m2=0.0))

    def trajectory(**values) -> bytes:
        core = PlantCore(plant_config({"layout": "series3", "noise_preset": "paper", "seed": 2} | values))
        core.start(0)
        assert core.truth is None
        rows = [np.concatenate([o.truth.eta, o.truth.nu, o.samples[-1].twist.ravel()])
                for o in run(core, 20, [2.0, 1.0, 0.5, -0.5])]
        return np.array(rows).tobytes()

    assert trajectory() == trajectory(**zeros)


def test_the_general_form_reduces_to_the_controllers_model():
    core = make(layout="parallel3")
    m = core.model
    plain = TruthDynamics(np.diag([m.m11, m.m22, m.m33]), np.diag([m.d11, m.d22, m.d33]),
                          np.zeros((0, 2)), np.zeros((0, 3)), np.zeros(2))
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, tau = rng.normal(size=6), rng.normal(size=3) * 5
        assert plain.state_derivative(q, tau) == pytest.approx(state_derivative(m, q, tau), abs=1e-12)
        assert plain.jacobian(q) == pytest.approx(state_jacobian(m, q), abs=1e-12)


@pytest.mark.parametrize("structure_model, spread", [("paper", 0.0), ("composite", 0.0), ("composite", 0.2)])
def test_the_analytic_jacobian_includes_quadratic_drag_and_the_current(structure_model, spread):
    core = make(layout="3x2", structure_model=structure_model, module_spread=spread, seed=4,
                current_mps=[0.15, -0.1], module_params_file=str(EXAMPLE))
    truth = core.truth
    tau = np.array([3.0, -1.0, 0.7])
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = rng.normal(size=6) * [3, 3, 2, 0.5, 0.3, 0.4]
        exact = central_jacobian(lambda y: truth.state_derivative(y, tau), q)
        assert truth.jacobian(q) == pytest.approx(exact, abs=1e-7)


# -- quadratic drag -------------------------------------------------------------------------------
def test_surge_decay_with_quadratic_drag_follows_the_closed_form():
    """m u' = -a u - b |u| u, u > 0: u(t) = a K E / (1 - b K E), E = exp(-a t / m), K = u0 / (a + b u0)."""
    core = make(layout="single", module_params_file=str(EXAMPLE))
    module, quad = load_truth_module(EXAMPLE)
    m, a, b = module.m11_kg, module.x_u_ns_per_m, quad.x_uu
    u0 = 1.2
    core.q = np.array([0.0, 0.0, 0.0, u0, 0.0, 0.0])
    k = u0 / (a + b * u0)
    for period in range(1, 51):
        out = core.step(period * T, np.zeros((1, 4)))
        e = math.exp(-a * period * 0.1 / m)
        assert out.truth.nu[0] == pytest.approx(a * k * e / (1.0 - b * k * e), rel=1e-8)
    assert core.q[4] == 0.0 and core.q[5] == 0.0
    linear_only = a * math.exp(-a * 5.0 / m) * u0 / a
    assert core.q[3] < 0.5 * linear_only, "the quadratic term takes out most of the speed above 0.5 m/s"


@pytest.mark.parametrize("structure_model", ["paper", "composite"])
def test_steady_surge_balances_linear_and_quadratic_drag_scaled_like_the_linear(structure_model):
    core = make(layout="parallel3", structure_model=structure_model, module_params_file=str(EXAMPLE))
    _, quad = load_truth_module(EXAMPLE)
    run(core, 600, [1.5, 1.5, 0.0, 0.0])
    force = 3 * 3.0
    # the paper's model scales X_|u|u like X_u (l = 1 for three abreast); the composite sums the modules
    b = quad.x_uu * (1.0 if structure_model == "paper" else 3.0)
    a = core.model.d11
    u_ss = (-a + math.sqrt(a * a + 4 * b * force)) / (2 * b)
    assert core.q[3] == pytest.approx(u_ss, rel=1e-6)
    # the paper's structure is directionally unstable at this speed (Munk moment (m22 - m11) u v against
    # d22 d33), so rounding-level sway and yaw grow; the composite's parallel-axis yaw drag holds them
    assert abs(core.q[4]) < (1e-4 if structure_model == "paper" else 1e-12)


def test_the_composite_sums_each_modules_drag_at_its_own_velocity():
    core = make(layout="series3", structure_model="composite", module_params_file=str(EXAMPLE))
    _, quad = load_truth_module(EXAMPLE)
    nu_r = np.array([0.3, -0.2, 0.5])
    q = np.array([0.0, 0.0, 0.0, *nu_r])
    linear = core.truth.damping @ nu_r
    wrench = np.zeros(3)
    for rx, ry in core.offsets:
        w = np.array([nu_r[0] - nu_r[2] * ry, nu_r[1] + nu_r[2] * rx, nu_r[2]])  # H(r) nu
        f = quad.as_array() * np.abs(w) * w
        wrench += [f[0], f[1], f[2] + rx * f[1] - ry * f[0]]  # H(r)^T f
    hydro = core.truth.mass @ (core.truth.nu_dot(q, np.zeros(3)))  # no current: M nu_dot = -C nu - D nu
    p = core.truth.mass @ nu_r
    coriolis = np.array([-p[1] * nu_r[2], p[0] * nu_r[2], p[1] * nu_r[0] - p[0] * nu_r[1]])
    assert -hydro == pytest.approx(coriolis + linear + wrench, abs=1e-12)


# -- the current ----------------------------------------------------------------------------------
@pytest.mark.parametrize("psi0, current", [(0.0, [0.0, 0.1]), (math.pi / 2, [0.1, 0.0]), (2.0, [0.0, 0.0])])
@pytest.mark.parametrize("structure_model", ["paper", "composite"])
def test_with_a_current_and_no_thrust_the_structure_drifts_with_the_water(structure_model, psi0, current):
    current = [0.08 * math.cos(psi0), 0.08 * math.sin(psi0)] if current == [0.0, 0.0] else current  # along x
    # the composite with the example's quadratic drag; the paper's model with module.yaml (with the
    # example's X_u its surge time constant is 15 s, too slow for 60 s)
    truth_file = str(EXAMPLE) if structure_model == "composite" else ""
    core = make(layout="parallel3", structure_model=structure_model, initial_pose=[1.0, 2.0, psi0],
                current_mps=current, module_params_file=truth_file)
    out = run(core, 600, [0.0, 0.0, 0.0, 0.0])[-1]
    psi, nu = core.q[2], core.q[3:6]
    c, s = math.cos(psi), math.sin(psi)
    over_ground = [c * nu[0] - s * nu[1], s * nu[0] + c * nu[1]]
    assert over_ground == pytest.approx(current, abs=1e-5)
    assert psi == pytest.approx(psi0, abs=1e-12), "a current along a body axis exerts no Munk moment"
    assert np.abs(core.truth.relative_velocity(core.q)).max() < 1e-5
    assert np.abs(out.truth.nu_dot).max() < 1e-5
    assert core.q[0:2] - [1.0, 2.0] == pytest.approx(np.array(current) * 60.0, abs=0.6)


def test_an_oblique_current_turns_the_hull_while_it_catches_up_then_it_drifts():
    core = make(layout="single", current_mps=[0.1, 0.1])
    out = run(core, 600, [0.0, 0.0, 0.0, 0.0])[-1]
    assert abs(core.q[2]) > 1e-4, "Munk moment (m22 - m11) u_r v_r while nu_r decays"
    psi = core.q[2]
    nu = core.q[3:6]
    over_ground = [math.cos(psi) * nu[0] - math.sin(psi) * nu[1], math.sin(psi) * nu[0] + math.cos(psi) * nu[1]]
    assert over_ground == pytest.approx([0.1, 0.1], abs=1e-6) and abs(nu[2]) < 1e-6
    odom = [smp for smp in out.samples if isinstance(smp, OdomSample)][-1]
    assert odom.twist[0, :2] == pytest.approx(nu[:2], abs=1e-15), "the sensors measure the motion over ground"


def test_the_current_is_in_the_diagnostics_and_the_log_line():
    status = clock_status(ClockStats("lockstep", current_mps=(0.0, 0.1)))
    assert status.value("current_x_mps") == "0" and float(status.value("current_y_mps")) == 0.1
    cfg = plant_config({"current_mps": [0.0, 0.1], "module_spread": 0.05, "module_params_file": str(EXAMPLE)})
    line = describe_truth(cfg)
    assert "current [0, 0.1] m/s" in line and "X_|u|u 6.7" in line and "mean factors" in line
    assert describe_truth(plant_config({})) == "truth: the controllers' model"


# -- module spread --------------------------------------------------------------------------------
def test_the_spread_is_reproducible_from_the_seed_and_clipped():
    a = make(layout="3x3", structure_model="composite", module_spread=0.05, seed=7).truth
    b = make(layout="3x3", structure_model="composite", module_spread=0.05, seed=7).truth
    c = make(layout="3x3", structure_model="composite", module_spread=0.05, seed=8).truth
    assert a.mass.tobytes() == b.mass.tobytes() and a.damping.tobytes() == b.damping.tobytes()
    assert np.abs(a.mass - c.mass).max() > 1e-3
    assert np.allclose(a.mass, a.mass.T) and np.all(np.linalg.eigvalsh(a.mass) > 0)
    wide = spread_factors(1, 1000, 0.5)
    assert wide.min() == 0.5 and wide.max() == 1.5
    f = spread_factors(7, 9, 0.05)
    assert f == pytest.approx(np.clip(1 + 0.05 * np.random.default_rng([7, 1]).standard_normal((9, 2)), 0.5, 1.5))
    assert abs(f.mean() - 1.0) < 0.05 and 0.0 < f.std() < 0.1


def test_the_spread_leaves_the_noise_draws_unchanged():
    def core(spread: float) -> PlantCore:
        c = PlantCore(plant_config({"layout": "parallel3", "structure_model": "composite", "noise_preset": "paper",
                                    "seed": 5, "module_spread": spread}))
        c.start(0)
        return c

    plain, spread = core(0.0), core(0.1)
    assert plain.truth is None and spread.truth is not None
    offsets_t = np.ascontiguousarray(plain.offsets.T)
    cmd = np.tile([2.0, 1.5, 0.5, -0.5], (3, 1))
    moved = 0.0
    for _ in range(20):
        outs = [c.step(c.t_ns + T, cmd) for c in (plain, spread)]
        assert outs[0].applied.efforts.tobytes() == outs[1].applied.efforts.tobytes(), "actuation noise"
        residuals = []
        for out in outs:
            truth, res = out.truth, []
            for smp in out.samples:
                if isinstance(smp, ImuSample):
                    exact = imu_sample(smp.t_ns, truth.nu, truth.nu_dot, offsets_t, np.zeros((3, 3)))
                    res.append(np.column_stack([smp.yaw_rate - exact.yaw_rate, smp.specific_force - exact.specific_force])
                               if smp.t_ns == truth.t_ns else None)
                else:
                    exact = odom_sample(smp.t_ns, truth.eta, truth.nu, offsets_t, np.zeros((3, 6)))
                    res.append(np.hstack([smp.pose - exact.pose, smp.twist - exact.twist])
                               if smp.t_ns == truth.t_ns else None)
            residuals.append([r for r in res if r is not None])
        for r0, r1 in zip(*residuals):
            assert r0 == pytest.approx(r1, abs=1e-12)
        moved = max(moved, float(np.abs(outs[0].truth.eta - outs[1].truth.eta).max()))
    assert moved > 1e-4, "the two plants did move apart"


def test_the_paper_model_takes_the_mean_spread_factors():
    core = make(layout="parallel3", module_spread=0.1, seed=3)
    k_m, k_d = spread_factors(3, 3, 0.1).mean(axis=0)
    m = core.model
    assert np.diag(core.truth.mass) == pytest.approx(k_m * np.array([m.m11, m.m22, m.m33]), rel=1e-15)
    assert np.diag(core.truth.damping) == pytest.approx(k_d * np.array([m.d11, m.d22, m.d33]), rel=1e-15)


# -- module files ---------------------------------------------------------------------------------
def test_the_example_matches_the_controllers_drag_where_it_was_linearised():
    module, quad = load_truth_module(EXAMPLE)
    model = load_module_params()
    assert module.m11_kg == model.m11_kg and module.m33_kgm2 == model.m33_kgm2
    for lin, q, model_lin, speed, rel in ((module.x_u_ns_per_m, quad.x_uu, model.x_u_ns_per_m, 0.7, 0.02),
                                          (module.y_v_ns_per_m, quad.y_vv, model.y_v_ns_per_m, 0.4, 1e-9),
                                          (module.n_r_nms_per_rad, quad.n_rr, model.n_r_nms_per_rad, 0.3, 0.01)):
        assert lin * speed + q * speed**2 == pytest.approx(model_lin * speed, rel=rel)
    with pytest.raises(ConfigError, match=r"^module\.(x_uu|y_vv|n_rr)_\w+: unknown parameter"):
        load_module_params(EXAMPLE)  # the controllers never read the truth's keys


def test_write_scaled_module_params_scales_mass_and_drag(tmp_path):
    out = write_scaled_module_params(EXAMPLE, tmp_path / "scaled.yaml", 0.8, 1.25)
    module, quad = load_truth_module(out)
    base, base_quad = load_truth_module(EXAMPLE)
    assert module.m11_kg == pytest.approx(0.8 * base.m11_kg) and module.m33_kgm2 == pytest.approx(0.8 * base.m33_kgm2)
    assert module.mass_kg == pytest.approx(0.8 * base.mass_kg), "the rigid mass bounds m11 and m22 from below"
    assert module.x_u_ns_per_m == pytest.approx(1.25 * base.x_u_ns_per_m)
    assert quad.y_vv == pytest.approx(1.25 * base_quad.y_vv)
    assert module.thrust_max_n == base.thrust_max_n and module.length_a_m == base.length_a_m
    plain = write_scaled_module_params("", tmp_path / "plain.yaml", 1.1, 0.9)
    assert load_module_params(plain).y_v_ns_per_m == pytest.approx(0.9 * load_module_params().y_v_ns_per_m), \
        "a file without truth keys stays a controllers' file"
    cfg = plant_config({"module_params_file": str(out)})
    assert cfg.module == module and cfg.quadratic_drag == quad
    with pytest.raises(ConfigError, match="^mass_scale: "):
        write_scaled_module_params(EXAMPLE, tmp_path / "bad.yaml", 0.0, 1.0)
    assert not (tmp_path / "bad.yaml").exists()
