"""Every node module runs on its own: ``python -m PKG.NODE --help`` answers with its parameters,
and ``--ros-args`` starts the node, which joins the graph and stops cleanly on SIGINT (exit 0)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from roboat_bringup.node_types import NODE_TYPES

# what a node needs besides its defaults to start by hand: namespace and required parameters
STANDALONE = {
    "plant": ("/sim", []),
    "ekf": ("/r2", []),
    "leader": ("/r1", ["-p", "reference_source:=topic"]),
    "follower": ("/r2", []),
    "recorder": ("", ["-p", "output_dir:={tmp}/bag"]),
}


def _env() -> dict[str, str]:
    # the session's leased domain and localhost discovery (tests/conftest.py) go to the child too
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST" and env["ROS_DOMAIN_ID"]
    return env


@pytest.mark.parametrize("kind", sorted(NODE_TYPES))
def test_help_lists_the_nodes_parameters(kind):
    node_type = NODE_TYPES[kind]
    done = subprocess.run([sys.executable, "-m", node_type.node_module, "--help"], env=_env(),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"usage: python -m {node_type.node_module} [--ros-args")
    for spec in node_type.param_specs():
        assert f"\n  {spec.name} = " in done.stdout, spec.name


@pytest.mark.parametrize("kind", sorted(NODE_TYPES))
def test_ros_args_start_the_node_and_sigint_stops_it(kind, ros, tmp_path):
    node_type = NODE_TYPES[kind]
    namespace, params = STANDALONE[kind]
    cmd = [sys.executable, "-m", node_type.node_module, "--ros-args", *(["-r", f"__ns:={namespace}"] if namespace else []),
           *(p.format(tmp=tmp_path) for p in params)]
    env = _env() | {"ROBOAT_STATS_DIR": str(tmp_path / "stats"), "ROS_LOG_DIR": str(tmp_path / "ros")}
    child = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    probe = ros.node("entry_point_probe")
    try:
        joined = ros.spin_until(lambda: (kind, namespace or "/") in probe.get_node_names_and_namespaces()
                                or child.poll() is not None, timeout_s=90.0)
        assert joined and child.poll() is None, f"{kind} did not start: {child.poll()}"
    finally:
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=30)
    assert child.returncode == 0, out
