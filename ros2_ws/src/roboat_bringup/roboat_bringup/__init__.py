"""Orchestrator (the replacement for ros2 launch), MCAP recorder, scenarios, run report and benchmarks."""
