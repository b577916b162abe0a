"""The topic contract, written once as data: names, types, QoS, frames, units, rates.

Nodes, the orchestrator, the recorder, ``docs/interfaces.md`` and the tests all read this module.
A real boat's driver replaces the simulator by serving the ``hardware`` topics of its robot's
namespace exactly as listed here.

Scopes:
  hardware  per robot ``/r<k>/...``: what the boat's driver serves and consumes
  robot     per robot: the robot's own estimator and controller outputs
  leader    only R1 (``/r1/...``)
  global    shared infrastructure (``/clock``, ``/diagnostics``)
  sim       simulation only: ground truth for recording and evaluation; no robot subscribes
  baseline  experiment baselines outside the communication-free system (off by default)
  fault     the record of injected faults (``run --fault``; only in runs that inject some)
  bag       written into the bag by the recorder, not published (no node subscribes or waits for it)

Frames (REP-103/REP-105): ``map`` is the world frame (ENU, z up; the LiDAR-NDT map), each
module's body frame is ``r<k>/base_link`` (x forward, y left, z up), the structure's centre of
mass is ``structure``.
"""

from __future__ import annotations

from dataclasses import dataclass

from roboat_model.layout import robot_namespace

WORLD_FRAME = "map"
STRUCTURE_FRAME = "structure"
THRUSTER_NAMES = ("left", "right", "anterior", "rear")  # f1..f4 of eq. AppliedForceMaxtrix


def base_frame(robot_index: int) -> str:
    return f"{robot_namespace(robot_index)}/base_link"


@dataclass(frozen=True)
class QosSpec:
    reliability: str  # "reliable" | "best_effort"
    durability: str  # "volatile" | "transient_local"
    depth: int  # keep_last depth


QOS = {
    # Sensor streams are reliable, not best-effort: a lockstep run is reproducible only if no sample
    # is lost. A driver that publishes best-effort is matched by the EKF's sensor_qos parameter.
    # Depths: a reliable keep_last writer drops what a slow reader has not acknowledged once its
    # history is full; 500 samples cover the recorder's lag in a 65-robot run on two cores (at
    # depth 100 it lost ~0.05 % of the IMU samples there, and commands: the recorder fell up to
    # 10 s of simulated time behind on a loaded machine, 100 periods at 10 Hz).
    "sensor": QosSpec("reliable", "volatile", 500),
    "command": QosSpec("reliable", "volatile", 500),
    "state": QosSpec("reliable", "volatile", 500),
    "latched": QosSpec("reliable", "transient_local", 1),
    "clock": QosSpec("reliable", "volatile", 100),
    "diagnostics": QosSpec("reliable", "volatile", 100),
    # a few events a run: a recorder that matched late still gets every one of them
    "events": QosSpec("reliable", "transient_local", 100),
}


@dataclass(frozen=True)
class TopicSpec:
    key: str
    name: str  # relative to the robot's namespace for per-robot scopes, absolute otherwise
    msg_type: str  # "pkg/msg/Type"
    scope: str
    qos: str  # key of QOS
    frame: str  # header.frame_id (``{ns}`` = the robot's namespace)
    rate: str
    units: str
    publisher: str
    subscribers: tuple[str, ...]
    description: str

    @property
    def per_robot(self) -> bool:
        return self.scope in ("hardware", "robot", "leader")

    def resolve(self, robot_index: int | None = None) -> str:
        """The absolute topic name (``robot_index`` needed for per-robot topics)."""
        if not self.per_robot:
            return self.name
        if robot_index is None:
            raise ValueError(f"topic {self.key!r} is per robot: give robot_index")
        return f"/{robot_namespace(robot_index)}/{self.name}"

    def names(self, robots: int) -> list[str]:
        """The absolute names this topic has in a team of ``robots`` (the leader's on R1 only)."""
        if self.scope == "leader":
            return [self.resolve(1)]
        if self.per_robot:
            return [self.resolve(k) for k in range(1, robots + 1)]
        return [self.name]


TOPICS: tuple[TopicSpec, ...] = (
    TopicSpec(
        "imu", "imu", "sensor_msgs/msg/Imu", "hardware", "sensor", "{ns}/base_link",
        "imu_rate_hz (plant, default 50 Hz)",
        "angular_velocity.z [rad/s] yaw rate; linear_acceleration.x/y [m/s^2] specific force in the "
        "body frame (z carries +g); covariances filled; orientation_covariance[0] = -1 (no orientation)",
        "plant / driver", ("ekf",),
        "The module's IMU, measured at the module's own position (omega x r and centripetal terms "
        "included), with noise.",
    ),
    TopicSpec(
        "lidar_odom", "lidar/odom", "nav_msgs/msg/Odometry", "hardware", "sensor", "map",
        "odom_rate_hz (plant, default 10 Hz)",
        "pose [m, quaternion] of the module in map; twist [m/s, rad/s] in child_frame_id "
        "{ns}/base_link; 6x6 covariances (x y z roll pitch yaw)",
        "plant / driver", ("ekf",),
        "LiDAR-NDT odometry of the module: its pose in the world frame and its body twist, with noise.",
    ),
    TopicSpec(
        "thrust_command", "thrusters/command", "sensor_msgs/msg/JointState", "hardware", "command",
        "{ns}/base_link", "control_rate_hz (default 10 Hz)",
        "name = [left, right, anterior, rear]; effort [N] (left/right push +x, anterior/rear push +y); "
        "position and velocity empty; in a run, header.frame_id = {ns}/base_link#<tag>: 32 hex digits of "
        "HMAC-SHA256 with the run's key over the robot, the stamp and the efforts "
        "(roboat_runtime.command_auth, docs/security.md)",
        "leader / follower", ("plant / driver",),
        "The module's four thruster forces for the period starting at header.stamp; a plant given the run's "
        "key obeys only commands with its tag.",
    ),
    TopicSpec(
        "ekf_odom", "ekf/odom", "nav_msgs/msg/Odometry", "robot", "state", "map",
        "control_rate_hz", "pose in map, twist in child_frame_id {ns}/base_link, covariances",
        "ekf", ("leader / follower",),
        "The robot's own fused estimate, stamped with the time of the measurements it includes.",
    ),
    TopicSpec(
        "ekf_accel", "ekf/accel", "geometry_msgs/msg/AccelWithCovarianceStamped", "robot", "state",
        "{ns}/base_link", "control_rate_hz",
        "linear.x/y [m/s^2] = u_dot, v_dot and angular.z [rad/s^2] = r_dot: rates of the body-frame "
        "velocity components (the follower law's nu_dot_i; the specific force adds omega x nu)",
        "ekf", ("follower",),
        "The robot's estimated body acceleration, same stamp as ekf/odom.",
    ),
    TopicSpec(
        "wrench", "wrench", "geometry_msgs/msg/WrenchStamped", "robot", "state", "{ns}/base_link",
        "control_rate_hz", "force.x/y [N], torque.z [N m] in the body frame",
        "leader / follower", ("recorder",),
        "The wrench d_i the robot's thrusters produce (B f after allocation and limits).",
    ),
    TopicSpec(
        "reference", "reference", "trajectory_msgs/msg/MultiDOFJointTrajectory", "leader", "latched",
        "map", "once (latched), or on change",
        "points: transforms = pose of the structure's centre of mass in map [m, quaternion]; "
        "velocities = body twist [m/s, rad/s]; time_from_start from header.stamp",
        "leader (from its file) or any planner", ("leader",),
        "The desired trajectory; only the leader receives it.",
    ),
    TopicSpec(
        "nmpc_path", "nmpc/path", "nav_msgs/msg/Path", "leader", "state", "map",
        "every path_every_n-th control period (leader, default 5: 2 Hz)",
        "poses [m, quaternion] of the predicted centre-of-mass path over the horizon",
        "leader", ("recorder",),
        "The NMPC's predicted path.",
    ),
    TopicSpec(
        "clock", "/clock", "rosgraph_msgs/msg/Clock", "global", "clock", "",
        "once per control period (lockstep mode)", "simulated time [s]",
        "plant", ("every node with use_sim_time",),
        "Simulated time; in lockstep mode it advances only when every robot has commanded the period.",
    ),
    TopicSpec(
        "diagnostics", "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "global", "diagnostics", "",
        "1 Hz per node, each at its own phase in the second", "key/value strings (units in the keys)",
        "every node", ("recorder", "orchestrator"),
        "Health, rates, rejected-message counts, solve times.",
    ),
    TopicSpec(
        "publisher_matches", "/roboat/publisher_matches", "diagnostic_msgs/msg/DiagnosticStatus", "global",
        "latched", "", "on every change of a publisher's matched subscriptions",
        "values: topic -> matched subscriptions (count)",
        "every node", ("orchestrator", "recorder"),
        "Each node's publishers as DDS matched them (name = the node). The ROS graph can list a "
        "subscription before the publishing writer matched it, and a volatile writer drops what it "
        "sends in between: the orchestrator starts the plant only once these counts reach the graph's.",
    ),
    TopicSpec(
        "truth_structure", "/sim/structure/odom", "nav_msgs/msg/Odometry", "sim", "state", "map",
        "control_rate_hz", "pose of the centre of mass in map; twist in child_frame_id structure",
        "plant", ("recorder", "orchestrator"),
        "Ground truth of the structure (simulation only; no robot subscribes).",
    ),
    TopicSpec(
        "truth_structure_accel", "/sim/structure/accel", "geometry_msgs/msg/AccelStamped", "sim", "state",
        "structure", "control_rate_hz", "u_dot, v_dot [m/s^2], r_dot [rad/s^2] at the centre of mass",
        "plant", ("recorder",),
        "Ground-truth body acceleration of the structure (simulation only).",
    ),
    TopicSpec(
        "truth_modules", "/sim/modules/poses", "geometry_msgs/msg/PoseArray", "sim", "state", "map",
        "control_rate_hz", "poses[k-1] = true pose of robot r<k> in map",
        "plant", ("recorder",),
        "Ground truth of every module (simulation only).",
    ),
    TopicSpec(
        "truth_thrust", "/sim/thrusters/applied", "sensor_msgs/msg/JointState", "sim", "state", "",
        "control_rate_hz", "name = r<k>/<thruster>; effort [N]: mean over the period (limits and lag) plus the "
        "actuation noise mapped to the thrusters, so B effort is the wrench applied; stamped at the period's start",
        "plant", ("recorder",),
        "What every thruster really produced (simulation only).",
    ),
    TopicSpec(
        "env_wrench", "/sim/environment/wrench", "geometry_msgs/msg/WrenchStamped", "sim", "state", "structure",
        "control_rate_hz", "force.x/y [N], torque.z [N m] in the structure's body axes at its centre of mass "
        "(Fossen's tau_env): the wind's and the waves' wrench, mean over the period; stamped at the period's start; "
        "zero with environment none",
        "plant", ("recorder",),
        "What the environment (run --environment) applied to the structure besides the thrusters (simulation only).",
    ),
    TopicSpec(
        "env_current", "/sim/environment/current", "geometry_msgs/msg/Vector3Stamped", "sim", "state", "map",
        "control_rate_hz", "vector.x/y [m/s]: the water's velocity at the centre of mass in map, held over the "
        "period; stamped at the period's start",
        "plant", ("recorder",),
        "The current the plant applied (the environment's, or the constant plant.current_mps; simulation only).",
    ),
    TopicSpec(
        "env_wind", "/sim/environment/wind", "geometry_msgs/msg/Vector3Stamped", "sim", "state", "map",
        "control_rate_hz", "vector.x/y [m/s]: the wind's velocity (toward) at 10 m in map, gusts included, held "
        "over the period; stamped at the period's start",
        "plant", ("recorder",),
        "The wind the plant applied (simulation only; the hull feels it lower, docs/model.md).",
    ),
    TopicSpec(
        "oracle_wrench", "/baseline/leader_wrench", "geometry_msgs/msg/WrenchStamped", "baseline", "state",
        "r1/base_link", "control_rate_hz", "force.x/y [N], torque.z [N m]",
        "leader (baseline 'oracle' only)", ("follower (baseline 'oracle' only)",),
        "The leader's wrench broadcast to every follower: a communicating team's baseline, outside "
        "the communication-free system and off by default.",
    ),
    TopicSpec(
        "faults", "/roboat/faults", "diagnostic_msgs/msg/DiagnosticStatus", "fault", "events", "",
        "on each injected fault's start, end and outcome (runs with --fault only)",
        "name = the fault's spec (e.g. kill:2@20); hardware_id = r<k>; message = what happened; values: "
        "kind, robot, sim_time_s [s] (when it happened), and per kind e.g. exit, commands",
        "orchestrator (kill, respawn), plant (thruster, dropout), the robot's command hook (nan, delay), "
        "the rogue publisher (rogue)", ("recorder",),
        "The record of the faults a run injected (roboat_bringup.faults), as the injector saw each happen.",
    ),
    TopicSpec(
        "scene", "/roboat/scene", "visualization_msgs/msg/MarkerArray", "bag", "latched", "map, r<k>/base_link",
        "once, at the bag's first log time",
        "ns hulls: a CUBE per module in r<k>/base_link, scale = length_a_m x width_b_m x height_m [m] "
        "(frame_locked); ns labels: the robot's name above it; ns walls: a LINE_STRIP per pool wall or canal "
        "bank in map [m]; ns reference: the reference path of the centre of mass, a LINE_STRIP in map [m]",
        "recorder (roboat_bringup.scene_markers, from the run's scene.json)", ("Foxglove / RViz, from the bag",),
        "What a viewer draws of the run: the modules' hulls, the walls and the reference path (docs/outputs.md).",
    ),
)

SERVICES = (
    # (name, type, server, description)
    ("/sim/start", "std_srvs/srv/Trigger", "plant",
     "Start integrating (the orchestrator calls it once the graph is ready; plant autostart=false)."),
)

_BY_KEY = {t.key: t for t in TOPICS}


def topic(key: str) -> TopicSpec:
    return _BY_KEY[key]


def topic_name(key: str, robot_index: int | None = None) -> str:
    return _BY_KEY[key].resolve(robot_index)


def expected_topics(robots: int, with_sim: bool = True, baselines: bool = False,
                    faults: bool = False) -> dict[str, str]:
    """Every topic a team of ``robots`` publishes: absolute name -> type (the fault record only in
    a run that injects faults; not the ``bag`` scope, which the recorder writes itself)."""
    names: dict[str, str] = {}
    for spec in TOPICS:
        if spec.scope == "sim" and not with_sim:
            continue
        if spec.scope == "baseline" and not baselines:
            continue
        if spec.scope == "fault" and not faults:
            continue
        if spec.scope == "bag":  # the recorder writes it: nobody publishes it
            continue
        names |= {name: spec.msg_type for name in spec.names(robots)}
    return names


def _display_name(t: TopicSpec) -> str:
    """The name the docs give a topic: per-robot ones as /r<k>/..., the leader's as /r1/..."""
    return t.name if not t.per_robot else ("/r1/" if t.scope == "leader" else "/r<k>/") + t.name


def markdown_table() -> str:
    """The topic table of docs/interfaces.md (a test keeps the doc equal to this)."""
    rows = ["| topic | type | scope | QoS | frame | rate | publisher → subscribers |", "|---|---|---|---|---|---|---|"]
    for t in TOPICS:
        name = _display_name(t)
        q = QOS[t.qos]
        qos = f"{t.qos}: {q.reliability}, {q.durability}, depth {q.depth}"
        frame = t.frame.replace("{ns}", "r<k>") or "—"
        rows.append(
            f"| `{name}` | `{t.msg_type}` | {t.scope} | {qos} | `{frame}` | {t.rate} | "
            f"{t.publisher} → {', '.join(t.subscribers)} |"
        )
    return "\n".join(rows)


def markdown_units() -> str:
    lines = []
    for t in TOPICS:
        name = _display_name(t)
        lines.append(f"- `{name}` — {t.description} Fields: {t.units}.")
    return "\n".join(lines)
