import pytest

from roboat_runtime.domain import lease_domain
from roboat_model.errors import ConfigError
from roboat_runtime.paramspec import ParamSpec, resolve
from roboat_runtime.rejects import RejectCounter


def test_domain_leases_are_exclusive():
    with lease_domain() as first, lease_domain() as second:
        assert first.domain_id != second.domain_id
        with pytest.raises(RuntimeError, match="in use"):
            lease_domain(first.domain_id)
    with lease_domain(first.domain_id) as again:  # released on exit
        assert again.domain_id == first.domain_id


SPECS = [
    ParamSpec("rate_hz", 10.0, "control rate", "Hz", min=0.5, max=1000.0),
    ParamSpec("mode", "lockstep", "clock mode", choices=("lockstep", "realtime")),
    ParamSpec("robots", 3, "team size", min=1),
]


def test_param_specs_check_values_and_name_the_field():
    assert resolve(SPECS, {"rate_hz": 20}, "plant")["rate_hz"] == 20.0  # ints accepted for floats
    with pytest.raises(ConfigError, match=r"^plant\.rate_hz: must be >= 0\.5 Hz, got 0$"):
        resolve(SPECS, {"rate_hz": 0}, "plant")
    with pytest.raises(ConfigError, match=r"^plant\.mode: must be one of lockstep, realtime"):
        resolve(SPECS, {"mode": "fast"}, "plant")
    with pytest.raises(ConfigError, match=r"^plant\.robots: expected an integer"):
        resolve(SPECS, {"robots": 2.5}, "plant")
    with pytest.raises(ConfigError, match=r"^plant\.colour: unknown parameter"):
        resolve(SPECS, {"colour": "red"}, "plant")


LIST_SPECS = [
    ParamSpec("weights", [1.0, 1.0], "weights"),
    ParamSpec("moments_m2", [], "second moments", "m^2", item=float),
    ParamSpec("topics", [], "topics", item=str),
]


def test_list_parameters_come_out_typed_for_ros():
    """rcl refuses a YAML list of ints and doubles mixed ([1, 0.5], as a user types it with --set)
    as a double array: float lists leave the check as floats only."""
    values = resolve(LIST_SPECS, {"weights": [1, 0.5], "moments_m2": [288, 40]}, "leader")
    assert values["weights"] == [1.0, 0.5] and all(type(v) is float for v in values["weights"] + values["moments_m2"])
    with pytest.raises(ConfigError, match=r"^leader\.weights: expected a list of numbers"):
        resolve(LIST_SPECS, {"weights": [1.0, "x"]}, "leader")
    with pytest.raises(ConfigError, match=r"^leader\.weights: expected a list of numbers"):
        resolve(LIST_SPECS, {"weights": [True, 1.0]}, "leader")
    with pytest.raises(ConfigError, match=r"^leader\.topics: expected a list of str"):
        resolve(LIST_SPECS, {"topics": ["/a", 3]}, "leader")


def test_reject_counter_counts_everything_but_logs_once_per_interval():
    now = [0.0]
    counter = RejectCounter(1.0, clock=lambda: now[0])
    assert counter.reject("r2", "NaN") is not None
    assert counter.reject("r2", "NaN") is None
    assert counter.reject("r3", "NaN") is not None  # per source
    now[0] = 1.5
    assert "3 rejected so far" in counter.reject("r2", "NaN")
    assert counter.total == 4
