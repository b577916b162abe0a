"""Offline simulators and the benchmarks: what the tests and ``./scripts/roboat bench`` use to
exercise the cores without a team (synthetic sensor data with known truth, closed loops of the
leader's and the followers' controllers). No node imports this package."""
