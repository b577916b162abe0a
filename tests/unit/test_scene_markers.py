"""The run's scene: taken from the team plan, kept in scene.json, serialised as a MarkerArray that
rclpy's own deserialiser (the visualization_msgs wheel) reads back."""

import json
import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message  # deserialisation only: no node, no DDS
from visualization_msgs.msg import Marker, MarkerArray

from roboat_bringup.scenarios import POOL, canal_walls, get_scenario
from roboat_bringup.scene_markers import (PATH_SPACING_M, Scene, load_scene, marker_array_cdr, scene_from_dict,
                                          scene_of, write_scene)
from roboat_bringup.team_plan import RunOptions, build_team_plan
from roboat_model.errors import ConfigError


@pytest.fixture(scope="module")
def parallel3(tmp_path_factory):
    return build_team_plan(RunOptions(scenario="parallel3"), tmp_path_factory.mktemp("run"))


def test_the_scene_is_the_plans_team_module_walls_and_reference(parallel3, module):
    scene = scene_of(parallel3)
    assert scene.robots == 3 and scene.hull_m == (module.length_a_m, module.width_b_m, module.height_m)
    assert scene.walls == (POOL,)
    eta = parallel3.scenario.trajectory().eta
    xy = np.asarray(scene.reference_xy)
    assert xy[0] == pytest.approx(eta[0, :2], abs=1e-4) and xy[-1] == pytest.approx(eta[-1, :2], abs=1e-4)  # 0.1 mm
    steps = np.hypot(*np.diff(xy, axis=0).T)
    assert steps[:-1].min() >= PATH_SPACING_M - 1e-4  # thinned, the last point kept
    # every reference point is near the drawn path (no corner cut by the thinning)
    d = np.min(np.hypot(eta[:, None, 0] - xy[None, :, 0], eta[:, None, 1] - xy[None, :, 1]), axis=1)
    assert d.max() < PATH_SPACING_M


def test_a_canal_has_its_two_banks(tmp_path):
    plan = build_team_plan(RunOptions(scenario="canal65"), tmp_path)
    scene = scene_of(plan)
    assert scene.robots == 65 and scene.walls == tuple(canal_walls())
    assert len(get_scenario("canal65").walls) == 2


def test_markers_read_back_with_rclpy(parallel3, module):
    scene = scene_of(parallel3)
    markers = deserialize_message(marker_array_cdr(scene), MarkerArray).markers
    hulls = [m for m in markers if m.ns == "hulls"]
    assert [(m.id, m.header.frame_id, m.type) for m in hulls] == [(k, f"r{k}/base_link", Marker.CUBE) for k in (1, 2, 3)]
    for m in hulls:
        assert (m.scale.x, m.scale.y, m.scale.z) == (module.length_a_m, module.width_b_m, module.height_m)
        assert m.frame_locked and m.pose.orientation.w == 1.0 and m.color.a > 0
    assert hulls[0].color != hulls[1].color == hulls[2].color  # the leader stands out
    labels = [m.text for m in markers if m.ns == "labels"]
    assert labels == ["r1 (leader)", "r2", "r3"]
    [walls] = [m for m in markers if m.ns == "walls"]
    assert walls.type == Marker.LINE_STRIP and walls.header.frame_id == "map"
    assert [(p.x, p.y) for p in walls.points] == list(POOL) and walls.scale.x > 0
    [path] = [m for m in markers if m.ns == "reference"]
    assert path.type == Marker.LINE_STRIP and path.header.frame_id == "map"
    assert [(p.x, p.y) for p in path.points] == [tuple(p) for p in scene.reference_xy]
    assert len({(m.ns, m.id) for m in markers}) == len(markers)  # a viewer keys markers by (ns, id)


def test_scene_json_round_trip_and_clear_errors(tmp_path, parallel3):
    path = tmp_path / "scene.json"
    scene = scene_of(parallel3)
    write_scene(scene, path)
    assert load_scene(path) == scene
    with pytest.raises(ConfigError, match=r"recorder.scene_file.*No such file"):
        load_scene(tmp_path / "missing.json")
    path.write_text("{not json")
    with pytest.raises(ConfigError, match="recorder.scene_file"):
        load_scene(path)
    good = scene.as_dict()
    for key, bad in (("robots", 0), ("hull_m", [0.9, -1, 0.1]), ("walls", [[[0, 0]]]),
                     ("reference_xy", [[0, math.nan]]), ("walls", [[[0, 0], "x"]])):
        path.write_text(json.dumps(good | {key: bad}))
        with pytest.raises(ConfigError, match=key):
            load_scene(path)


def test_a_scene_without_walls_or_path_still_draws_every_hull():
    scene = scene_from_dict({"robots": 2, "hull_m": [1, 0.5, 0.2], "walls": [], "reference_xy": []})
    assert scene == Scene(2, (1.0, 0.5, 0.2), (), ())
    markers = deserialize_message(marker_array_cdr(scene), MarkerArray).markers
    assert sorted({m.ns for m in markers}) == ["hulls", "labels"]


def _field_type(store, msg_type, fields):
    """The type at the end of a field path (``a.b[0].c``) of ``msg_type``, per rosbags' definitions."""
    node = (2, msg_type)  # Nodetype.NAME
    for part in fields:
        name, index = part.partition("[")[::2]
        if node[0] != 2:
            raise KeyError(f"{part}: not a message")
        node = dict(store.fielddefs[node[1]][1])[name]
        if index:
            assert node[0] in (3, 4), f"{part}: not an array"  # ARRAY, SEQUENCE
            node = node[1][0]
    return node


def test_the_foxglove_layout_names_recorded_topics_and_their_fields(repo):
    from rosbags.typesys import Stores, get_typestore

    from roboat_bringup.derived_topics import DerivedTopics
    from roboat_runtime import contract

    store = get_typestore(Stores.ROS2_JAZZY)
    layout = json.loads((repo / "docs/foxglove/roboat.json").read_text())
    recorded = contract.expected_topics(3)
    recorded |= {t: v[0] for t, v in DerivedTopics(recorded, b"").topics.items()}
    panels = layout["configById"]
    assert {p.split("!")[0] for p in panels} >= {"3D", "Plot", "DiagnosticSummary", "DiagnosticStatusPanel"}
    for topic in panels["3D!scene"]["topics"]:
        assert topic in recorded, topic
    assert panels["3D!scene"]["followTf"] == "map" and "/roboat/scene" in panels["3D!scene"]["topics"]
    paths = [p["value"] for key, panel in panels.items() if key.startswith("Plot!") for p in panel["paths"]]
    assert len(paths) >= 8
    for value in paths:
        topic = max((t for t in recorded if value.startswith(t + ".")), key=len)
        node = _field_type(store, recorded[topic], value[len(topic) + 1:].split("."))
        assert node == (1, ("float64", 0)), value  # a plottable number
    for key in ("DiagnosticSummary!nodes", "DiagnosticStatusPanel!status"):
        assert panels[key]["topicToRender"] == "/diagnostics"
    # Studio shows a diagnostic status only for a selected hardware id; the robots' diagnostics carry theirs.
    assert panels["DiagnosticStatusPanel!status"]["selectedHardwareId"] in {"r1", "r2", "r3"}
    # Studio titles a panel from foxglovePanelTitle and ignores any other key.
    assert all(panel.get("foxglovePanelTitle") and "title" not in panel for panel in panels.values())

    def ids(node):
        return [node] if isinstance(node, str) else ids(node["first"]) + ids(node["second"])

    assert sorted(ids(layout["layout"])) == sorted(panels)  # every panel placed, once


def test_the_still_of_a_bag_places_the_hulls_by_their_transforms(tmp_path, parallel3):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from test_bag_tf import odometry, pose_array

    from roboat_bringup.bag.writer import BagWriter
    from roboat_bringup.derived_topics import DerivedTopics
    from roboat_bringup.scene_render import read_bag, render
    from roboat_runtime import contract

    bag = BagWriter(tmp_path / "run" / "bag", flush_period_s=0.0)
    derived = DerivedTopics(contract.expected_topics(3), marker_array_cdr(scene_of(parallel3)))
    poses = [(2.0, 1.2 + 0.45 * k, 0.5) for k in range(3)]
    for period in range(3):
        stamp = period * 100_000_000
        derived.record(bag, "/sim/modules/poses", pose_array(stamp, [(x + 0.1 * period, y, p) for x, y, p in poses]),
                       stamp)
        derived.record(bag, "/sim/structure/odom", odometry(stamp, (2.1, 1.65, 0.5), "structure"), stamp)
    bag.close()
    frames, markers, _path, at_s = read_bag(tmp_path / "run" / "bag", 0.15)  # the second period's
    assert at_s == pytest.approx(0.15) and len([m for m in markers if m.ns == "hulls"]) == 3
    rot, p = frames["r2/base_link"]
    assert p == pytest.approx([2.1, 1.65, 0.0]) and rot[:2, 0] == pytest.approx([math.cos(0.5), math.sin(0.5)])
    out = render(tmp_path / "run", tmp_path / "still.png", 0.15)
    assert out.stat().st_size > 10_000
