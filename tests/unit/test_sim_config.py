"""roboat_sim.plant_config: defaults, validation (ConfigError naming the field), and config/plant.yaml."""

from __future__ import annotations

import math

import pytest
import yaml

from roboat_model.errors import ConfigError

from roboat_model.params import load_module_params

from roboat_sim.plant_config import plant_config



def test_defaults_give_exact_integer_nanosecond_periods_and_sample_times():
    cfg = plant_config({})
    assert cfg.control_period_ns == 100_000_000 and cfg.integration_dt_ns == 20_000_000
    assert [cfg.imu.time_ns(0, n) for n in range(6)] == [0, 20_000_000, 40_000_000, 60_000_000, 80_000_000, 100_000_000]
    assert [cfg.odom.time_ns(0, n) for n in range(3)] == [0, 100_000_000, 200_000_000]
    assert cfg.layout.name == "parallel3" and cfg.robots == 3
    assert cfg.mode == "lockstep" and cfg.structure_model == "paper" and cfg.autostart
    assert cfg.command_timeout_ns == 500_000_000 and cfg.duration_ns == 0
    assert cfg.noise.odom_linear_velocity_std_mps == pytest.approx(0.1)
    assert cfg.current_mps == (0.0, 0.0) and cfg.module_spread == 0.0 and not cfg.quadratic_drag.active


def test_a_third_of_a_period_stays_exact_at_every_boundary():
    cfg = plant_config({"imu_rate_hz": 30.0})
    assert cfg.imu.time_ns(0, 3) == 100_000_000 and cfg.imu.time_ns(0, 300) == 10_000_000_000
    assert cfg.imu.time_ns(0, 1) == 33_333_333


@pytest.mark.parametrize("values, field", [
    ({"integration_dt_s": 0.03}, "plant.integration_dt_s"),
    ({"integration_dt_s": 0.2}, "plant.integration_dt_s"),
    ({"imu_rate_hz": 25.0}, "plant.imu_rate_hz"),
    ({"odom_rate_hz": 5.0}, "plant.odom_rate_hz"),
    ({"control_rate_hz": 0.0}, "plant.control_rate_hz"),
    ({"mode": "fast"}, "plant.mode"),
    ({"structure_model": "cfd"}, "plant.structure_model"),
    ({"noise_preset": "loud"}, "plant.noise_preset"),
    ({"noise_preset": "custom", "noise_imu_accel_std_mps2": -0.1}, "plant.noise_imu_accel_std_mps2"),
    ({"layout": "zigzag"}, "plant.layout"),
    ({"layout_rows": ["FLX"]}, "plant.layout_rows"),
    ({"layout_rows": ["FFF"]}, "plant.layout_rows"),
    ({"initial_pose": [0.0, 1.0]}, "plant.initial_pose"),
    ({"command_timeout_s": 0.0}, "plant.command_timeout_s"),
    ({"thruster_time_constant_s": -1.0}, "plant.thruster_time_constant_s"),
    ({"seed": -3}, "plant.seed"),
    ({"module_params_file": "/nonexistent/module.yaml"}, "plant.module_params_file"),
    ({"rate": 3}, "plant.rate"),
    ({"current_mps": [0.0, 0.1, 0.0]}, "plant.current_mps"),
    ({"current_mps": [math.nan, 0.0]}, "plant.current_mps"),
    ({"current_mps": [0.0, math.inf]}, "plant.current_mps"),
    ({"current_mps": [6.0, 0.0]}, "plant.current_mps"),
    ({"current_mps": 0.1}, "plant.current_mps"),
    ({"module_spread": -0.05}, "plant.module_spread"),
    ({"module_spread": 0.8}, "plant.module_spread"),
])
def test_bad_values_raise_config_error_naming_the_field(values, field):
    with pytest.raises(ConfigError) as err:
        plant_config(values)
    assert str(err.value).startswith(field + ": "), str(err.value)
    assert "\n" not in str(err.value)


def test_realtime_mode_accepts_any_sensor_rate():
    cfg = plant_config({"mode": "realtime", "imu_rate_hz": 33.0})
    assert cfg.imu.time_ns(0, 33) == pytest.approx(1e9, abs=1)


def test_layout_rows_override_the_layout_and_custom_noise_is_used():
    cfg = plant_config({"layout": "canal65", "layout_rows": ["F", "L"], "noise_preset": "custom",
                        "noise_imu_accel_std_mps2": 0.5, "structure_model": "composite"})
    assert cfg.robots == 2 and cfg.layout.cells[0] == (0, 0)
    assert cfg.noise.imu_accel_std_mps2 == 0.5
    assert plant_config({"noise_preset": "paper", "noise_imu_accel_std_mps2": 0.5}).noise.imu_accel_std_mps2 == (
        pytest.approx(0.03)), "custom values apply only with the custom preset"




def test_the_truth_keys_of_the_plants_module_file_are_read_and_checked(tmp_path):
    path = tmp_path / "truth.yaml"
    path.write_text(yaml.safe_dump(load_module_params().as_dict() | {"x_uu_ns2_per_m2": 6.7, "n_rr_nms2_per_rad2": 0.4}))
    cfg = plant_config({"module_params_file": str(path), "current_mps": [0, 0.1], "module_spread": 0.05})
    assert (cfg.quadratic_drag.x_uu, cfg.quadratic_drag.y_vv, cfg.quadratic_drag.n_rr) == (6.7, 0.0, 0.4)
    assert cfg.module == load_module_params() and cfg.current_mps == (0.0, 0.1) and cfg.module_spread == 0.05
    for key, value in (("y_vv_ns2_per_m2", -1.0), ("x_uu_ns2_per_m2", "fast"), ("n_rr_nms2_per_rad2", math.nan)):
        path.write_text(yaml.safe_dump(load_module_params().as_dict() | {key: value}))
        with pytest.raises(ConfigError) as err:
            plant_config({"module_params_file": str(path)})
        assert str(err.value).startswith(f"module.{key}: ") and "\n" not in str(err.value)
    path.write_text("m11_kg: [1\n")
    with pytest.raises(ConfigError, match="^plant.module_params_file: .* is not valid YAML"):
        plant_config({"module_params_file": str(path)})
