"""One process hosting several nodes on one executor (one DDS participant).

    python -m roboat_bringup.ros.host --name robots-2 --executor events \\
        --node ekf@r2=run/params/ekf.yaml --node follower@r2=run/params/follower.yaml ...

Why: Fast DDS in LOCALHOST mode discovers only ~32 participants, so a 65-robot team cannot be 130
processes; the orchestrator packs several robots' nodes per process for large teams. Each node gets
its own parameter files (``Node(cli_args=[--ros-args --params-file ...])``), so node types never
see each other's keys.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any, Callable

from rclpy.parameter import Parameter
from rclpy.type_description_service import START_TYPE_DESCRIPTION_SERVICE_PARAM

from roboat_bringup.node_types import NODE_TYPES
from roboat_runtime.ros.runner import EXECUTORS, run_nodes


def parse_node(spec: str) -> tuple[str, str, list[str]]:
    """``type@namespace=file1,file2`` -> (type, namespace, files)."""
    head, _, files = spec.partition("=")
    kind, _, namespace = head.partition("@")
    if kind not in NODE_TYPES:
        raise SystemExit(f"host: unknown node type {kind!r} in {spec!r} (types: {', '.join(NODE_TYPES)})")
    return kind, namespace, [f for f in files.split(",") if f]


def without_services() -> dict[str, Any]:
    """A node's constructor options that leave out rclpy's parameter services and its
    ``~/get_type_description`` service (``--no-parameter-services``: roboat_bringup.team)."""
    return {"start_parameter_services": False,
            "parameter_overrides": [Parameter(START_TYPE_DESCRIPTION_SERVICE_PARAM, value=False)]}


def builder(kind: str, namespace: str, files: list[str], parameter_services: bool = True) -> Callable[[], object]:
    def build() -> object:
        cls = NODE_TYPES[kind].load_class()
        cli = ["--ros-args"]
        for f in files:
            cli += ["--params-file", f]
        return cls(namespace=namespace, cli_args=cli, **({} if parameter_services else without_services()))

    return build


def profile_file(profile_dir: str, process_name: str) -> str:
    """Where a process's profile goes, the directory made first: a bad path fails before the run,
    not after it (the profile of a whole run lost)."""
    os.makedirs(profile_dir, exist_ok=True)
    return os.path.join(profile_dir, f"{process_name}.pstats")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="roboat_host")
    parser.add_argument("--name", required=True, help="process name (logs, stats)")
    parser.add_argument("--executor", choices=EXECUTORS, default="single")
    parser.add_argument("--node", action="append", required=True, help="type@namespace=params.yaml[,more.yaml]")
    parser.add_argument("--no-parameter-services", dest="parameter_services", action="store_false",
                        help="start the nodes without rclpy's parameter and type-description services")
    args, ros_args = parser.parse_known_args(argv)
    nodes = [parse_node(s) for s in args.node]
    builders = [builder(kind, ns, files, args.parameter_services) for kind, ns, files in nodes]
    profile_dir = os.environ.get("ROBOAT_PROFILE_DIR")
    if profile_dir:  # developers: cProfile every process of a run (pstats files per process)
        import cProfile
        import time

        # CPU time: on the wall clock a node's profile is mostly its wait in spin_once
        profiler = cProfile.Profile(time.process_time)
        out = profile_file(profile_dir, args.name)
        code = profiler.runcall(run_nodes, builders, args.name, args=["host", *ros_args], executor=args.executor)
        profiler.dump_stats(out)
        sys.exit(code)
    sys.exit(run_nodes(builders, args.name, args=["host", *ros_args], executor=args.executor))


if __name__ == "__main__":
    main()
