"""Which processes a run starts, with which nodes, and what the ROS graph must show before the
plant may start (pure)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from roboat_bringup.hosts import Parts
from roboat_bringup.team_plan import TeamPlan
from roboat_runtime import contract
from roboat_model.layout import robot_namespace


# rclpy's EventsExecutor: ~3x less CPU per message than the SingleThreadedExecutor, which rebuilds
# its wait set for every callback (docs/design.md).
EXECUTOR = "events"


@dataclass(frozen=True)
class ProcessSpec:
    name: str
    nodes: tuple[str, ...]  # "type@namespace=params.yaml"
    executor: str
    # rclpy's parameter and type-description services on every node: 7 services, 14 DDS endpoints
    # a node. A process hosting several robots (large teams) starts its nodes without them: at
    # N = 65 they were most of the team's endpoints and a third of its start-up
    # (docs/performance.md). The nodes' parameters are read-only and in the run's params/ files.
    parameter_services: bool = True


def process_group(name: str) -> str:
    """The kind of a process of ``process_specs``: plant, recorder, or robots (``r<k>`` and
    ``robots-<i>-<j>``)."""
    return name if name in ("plant", "recorder") else "robots"


def node_group(node: str) -> str:
    """The group of STOP_ORDER a node's process belongs to, from its full name (``node_names``)."""
    return {"/sim/plant": "plant", "/recorder": "recorder"}.get(node, "robots")


def process_specs(plan: TeamPlan, params_dir: Path, parts: Parts | None = None) -> list[ProcessSpec]:
    """The processes of the team, or of the ``parts`` this host runs (``run --only``): a group of
    robots hosted together keeps its robots of ``parts``."""
    def node(kind: str, namespace: str) -> str:
        return f"{kind}@{namespace}={params_dir / (kind + '.yaml')}"

    specs = []
    if plan.options.record and (parts is None or parts.recorder):
        specs.append(ProcessSpec("recorder", (node("recorder", ""),), EXECUTOR))
    groups = plan.robot_groups if parts is None else [g for g in (tuple(k for k in group if k in parts.robots)
                                                                  for group in plan.robot_groups) if g]
    for group in groups:
        nodes = []
        for k in group:
            ns = robot_namespace(k)
            nodes += [node("ekf", ns), node("leader" if k == 1 else "follower", ns)]
        name = robot_namespace(group[0]) if len(group) == 1 else f"robots-{group[0]}-{group[-1]}"
        specs.append(ProcessSpec(name, tuple(nodes), EXECUTOR, parameter_services=len(group) == 1))
    if plan.with_plant and (parts is None or parts.plant):
        specs.append(ProcessSpec("plant", (node("plant", "sim"),), EXECUTOR))
    return specs


def node_names(specs: list[ProcessSpec]) -> list[str]:
    """The full ROS names of the specs' nodes ('/r1/ekf', '/sim/plant', '/recorder'): every node
    class names its node after its type, in the spec's namespace."""
    names = []
    for spec in specs:
        for node in spec.nodes:
            kind, _, rest = node.partition("@")
            namespace = rest.partition("=")[0].strip("/")
            names.append(f"/{namespace}/{kind}" if namespace else f"/{kind}")
    return names


def graph_expectations(plan: TeamPlan) -> dict[str, tuple[int, int]]:
    """topic -> (minimum publishers, minimum subscribers) once every process is up."""
    rec = 1 if plan.options.record else 0
    expect: dict[str, tuple[int, int]] = {}
    for k in range(1, plan.layout.robots + 1):
        follower = k > 1
        expect[contract.topic_name("imu", k)] = (1, 1 + rec)
        expect[contract.topic_name("lidar_odom", k)] = (1, 1 + rec)
        expect[contract.topic_name("thrust_command", k)] = (1, 1 + rec)
        expect[contract.topic_name("ekf_odom", k)] = (1, 1 + rec)
        expect[contract.topic_name("ekf_accel", k)] = (1, (1 if follower else 0) + rec)
        expect[contract.topic_name("wrench", k)] = (1, rec)
    expect[contract.topic_name("reference", 1)] = (1, rec)
    if plan.followers.baseline == "oracle" and plan.layout.robots > 1:
        # the followers wait for it, and the recorder must have it from the first period on
        expect[contract.topic_name("oracle_wrench")] = (1, plan.layout.robots - 1 + rec)
    expect[contract.topic_name("nmpc_path", 1)] = (1, rec)
    if plan.with_plant:
        for key in ("truth_structure", "truth_structure_accel", "truth_modules", "truth_thrust", "env_wrench",
                    "env_current", "env_wind"):
            expect[contract.topic_name(key)] = (1, rec)
        if plan.lockstep:
            expect[contract.topic_name("clock")] = (1, 1)
    elif plan.lockstep:
        expect[contract.topic_name("clock")] = (1, 0)  # the external plant must serve /clock
    return expect


def own_topics(plan: TeamPlan) -> set[str]:
    """The topics of ``graph_expectations`` that processes of this run publish. The others report
    nothing: with --plant none what the contract has the plant publish (the sensors, /clock) comes
    from the drivers, and with leader.reference_source topic the reference from a planner."""
    external: set[str] = set()
    for spec in contract.TOPICS:
        from_drivers = spec.publisher.startswith("plant") and not plan.with_plant
        from_planner = spec.key == "reference" and plan.params["leader"]["reference_source"] == "topic"
        if from_drivers or from_planner:
            external |= set(spec.names(plan.layout.robots))
    return set(graph_expectations(plan)) - external


def unmatched_publishers(expectations: dict[str, tuple[int, int]], own: set[str],
                         reports: dict[str, dict[str, int]]) -> list[str]:
    """Our topics whose publishers DDS has not yet matched with as many subscriptions as the graph
    expects, from the nodes' publisher_matches reports, as 'topic: ...' lines (empty = ready).

    The graph is not enough: it can list a subscription before the publisher's writer matched it,
    and what a volatile writer sends in between is lost."""
    gaps = []
    for name in sorted(own):
        pubs, subs = expectations[name]
        counts = [by_topic[name] for by_topic in reports.values() if name in by_topic]
        if len(counts) < pubs:
            gaps.append(f"{name}: {len(counts)}/{pubs} publishers reported")
        elif min(counts, default=subs) < subs:
            gaps.append(f"{name}: a publisher matched {min(counts)}/{subs} subscriptions")
    return gaps
