"""The run's scene for a 3D viewer: the modules' hulls, the walls and the reference path (pure).

Entry points: :func:`scene_of` (the team plan -> :class:`Scene`), :func:`write_scene` /
:func:`load_scene` (the run's ``scene.json``: the orchestrator writes it before the team starts,
the recorder reads it), :func:`marker_array_cdr` (Scene -> the CDR bytes of a
``visualization_msgs/msg/MarkerArray``, serialised with rosbags' Jazzy type store, so no node and
no rclpy is needed).

The markers (namespaces, as a viewer lists them):

* ``hulls``: one CUBE per module, id k for r<k>, in the module's ``r<k>/base_link``, centred on
  its origin, sized from the module parameters (length_a_m x width_b_m x height_m), the leader
  orange and the followers blue; ``frame_locked`` so a viewer moves it with the frame's transform;
* ``labels``: the robot's name over its hull (TEXT_VIEW_FACING, frame-locked too);
* ``walls``: one LINE_STRIP per wall polyline of the scenario (the pool's edges, the canal's
  two banks) in ``map``;
* ``reference``: the reference path of the structure's centre of mass, a LINE_STRIP in ``map``
  (the scenario's or ``--trajectory``'s; a planner's reference over the topic is not known
  before the run and is not drawn).

Stamps are zero: with ``frame_locked`` a viewer draws a marker with the latest transform of its frame.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from roboat_model.errors import ConfigError
from roboat_runtime import contract

MARKER_ARRAY_TYPE = "visualization_msgs/msg/MarkerArray"
SCENE_FIELD = "recorder.scene_file"
PATH_SPACING_M = 0.05  # reference points closer than this to the previous one are left out
WALL_WIDTH_M = 0.10
PATH_WIDTH_M = 0.04
LABEL_HEIGHT_M = 0.20
LEADER_RGBA = (1.0, 0.55, 0.10, 0.9)
FOLLOWER_RGBA = (0.20, 0.45, 0.85, 0.9)
WALL_RGBA = (0.55, 0.50, 0.45, 1.0)
PATH_RGBA = (0.10, 0.70, 0.20, 1.0)
LABEL_RGBA = (1.0, 1.0, 1.0, 1.0)
CUBE, LINE_STRIP, TEXT_VIEW_FACING = 1, 4, 9  # visualization_msgs/Marker types

Polyline = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Scene:
    robots: int
    hull_m: tuple[float, float, float]  # length a, width b, height [m] of one module
    walls: tuple[Polyline, ...]  # in map [m]
    reference_xy: Polyline  # the centre of mass's path in map [m]

    def as_dict(self) -> dict[str, Any]:
        return {"robots": self.robots, "hull_m": list(self.hull_m),
                "walls": [[list(p) for p in w] for w in self.walls],
                "reference_xy": [list(p) for p in self.reference_xy]}


def _thinned(xy: np.ndarray, spacing_m: float = PATH_SPACING_M) -> Polyline:
    """The points of ``xy`` at least ``spacing_m`` from the previous kept one, and the last point."""
    kept = [xy[0]]
    for p in xy[1:]:
        if np.hypot(*(p - kept[-1])) >= spacing_m:
            kept.append(p)
    if len(xy) > 1 and not np.array_equal(kept[-1], xy[-1]):
        kept.append(xy[-1])
    return tuple((round(float(x), 4), round(float(y), 4)) for x, y in kept)


def scene_of(plan: Any) -> Scene:
    """The scene of a team plan (roboat_bringup.team_plan.TeamPlan): its team, module, walls and
    reference."""
    m = plan.module
    return Scene(plan.layout.robots, (m.length_a_m, m.width_b_m, m.height_m),
                 tuple(tuple((float(x), float(y)) for x, y in w) for w in plan.scenario.walls),
                 _thinned(np.asarray(plan.scenario.trajectory().eta[:, :2], dtype=float)))


def write_scene(scene: Scene, path: Path) -> None:
    Path(path).write_text(json.dumps(scene.as_dict()) + "\n")


def _finite_pairs(value: Any, what: str, at_least: int) -> Polyline:
    if not isinstance(value, list) or len(value) < at_least:
        raise ValueError(f"{what}: expected a list of at least {at_least} [x, y] points")
    out = []
    for p in value:
        if (not isinstance(p, list) or len(p) != 2
                or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in p)):
            raise ValueError(f"{what}: {p!r} is not a finite [x, y] point")
        out.append((float(p[0]), float(p[1])))
    return tuple(out)


def scene_from_dict(data: Any) -> Scene:
    """The Scene of ``data`` (what :meth:`Scene.as_dict` gives); ValueError naming the bad key."""
    if not isinstance(data, dict):
        raise ValueError("expected a JSON object")
    robots = data.get("robots")
    if not isinstance(robots, int) or isinstance(robots, bool) or robots < 1:
        raise ValueError(f"robots: expected an integer >= 1, got {robots!r}")
    hull = data.get("hull_m")
    if (not isinstance(hull, list) or len(hull) != 3
            or not all(isinstance(v, (int, float)) and math.isfinite(v) and v > 0 for v in hull)):
        raise ValueError(f"hull_m: expected [length, width, height] > 0 m, got {hull!r}")
    walls = data.get("walls")
    if not isinstance(walls, list):
        raise ValueError("walls: expected a list of polylines")
    return Scene(robots, tuple(float(v) for v in hull),
                 tuple(_finite_pairs(w, f"walls[{i}]", 2) for i, w in enumerate(walls)),
                 _finite_pairs(data.get("reference_xy"), "reference_xy", 0))


def load_scene(path: str | Path) -> Scene:
    """The scene in ``path``; a ConfigError naming the recorder's scene_file if it cannot be read."""
    try:
        return scene_from_dict(json.loads(Path(path).read_text()))
    except OSError as err:
        raise ConfigError(SCENE_FIELD, f"{path}: {err.strerror or err}") from None
    except ValueError as err:  # JSONDecodeError is one
        raise ConfigError(SCENE_FIELD, f"{path}: {err}") from None


# -- markers ---------------------------------------------------------------------------------
def marker_specs(scene: Scene) -> list[dict[str, Any]]:
    """Every marker of the scene as plain values (what :func:`marker_array_cdr` serialises)."""
    a, b, h = scene.hull_m
    specs: list[dict[str, Any]] = []
    for k in range(1, scene.robots + 1):
        frame = contract.base_frame(k)
        specs.append({"ns": "hulls", "id": k, "type": CUBE, "frame": frame, "position": (0.0, 0.0, 0.0),
                      "scale": (a, b, h), "rgba": LEADER_RGBA if k == 1 else FOLLOWER_RGBA, "frame_locked": True})
        specs.append({"ns": "labels", "id": k, "type": TEXT_VIEW_FACING, "frame": frame,
                      "position": (0.0, 0.0, h + LABEL_HEIGHT_M), "scale": (0.0, 0.0, LABEL_HEIGHT_M),
                      "rgba": LABEL_RGBA, "frame_locked": True,
                      "text": frame.split("/")[0] + (" (leader)" if k == 1 else "")})
    for i, wall in enumerate(scene.walls):
        specs.append({"ns": "walls", "id": i, "type": LINE_STRIP, "frame": contract.WORLD_FRAME,
                      "scale": (WALL_WIDTH_M, 0.0, 0.0), "rgba": WALL_RGBA, "points": wall})
    if len(scene.reference_xy) >= 2:
        specs.append({"ns": "reference", "id": 0, "type": LINE_STRIP, "frame": contract.WORLD_FRAME,
                      "scale": (PATH_WIDTH_M, 0.0, 0.0), "rgba": PATH_RGBA, "points": scene.reference_xy})
    return specs


def marker_array_cdr(scene: Scene) -> bytes:
    """The CDR bytes of the scene's ``visualization_msgs/msg/MarkerArray``."""
    from roboat_bringup.bag_tf import typestore

    store = typestore()
    t = store.types
    time0 = t["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
    point = t["geometry_msgs/msg/Point"]
    empty = np.zeros(0, dtype=np.uint8)

    def marker(spec: dict[str, Any]) -> Any:
        header = t["std_msgs/msg/Header"](stamp=time0, frame_id=spec["frame"])
        pose = t["geometry_msgs/msg/Pose"](position=point(*spec.get("position", (0.0, 0.0, 0.0))),
                                           orientation=t["geometry_msgs/msg/Quaternion"](0.0, 0.0, 0.0, 1.0))
        return t["visualization_msgs/msg/Marker"](
            header=header, ns=spec["ns"], id=spec["id"], type=spec["type"], action=0, pose=pose,
            scale=t["geometry_msgs/msg/Vector3"](*spec["scale"]),
            color=t["std_msgs/msg/ColorRGBA"](*spec["rgba"]),
            lifetime=t["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            frame_locked=spec.get("frame_locked", False),
            points=[point(x, y, 0.0) for x, y in spec.get("points", ())], colors=[],
            texture_resource="",
            texture=t["sensor_msgs/msg/CompressedImage"](header=t["std_msgs/msg/Header"](stamp=time0, frame_id=""),
                                                          format="", data=empty),
            uv_coordinates=[], text=spec.get("text", ""), mesh_resource="",
            mesh_file=t["visualization_msgs/msg/MeshFile"](filename="", data=empty),
            mesh_use_embedded_materials=False,
        )

    msg = t[MARKER_ARRAY_TYPE](markers=[marker(s) for s in marker_specs(scene)])
    return bytes(store.serialize_cdr(msg, MARKER_ARRAY_TYPE))
