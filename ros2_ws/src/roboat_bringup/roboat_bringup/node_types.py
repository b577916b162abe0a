"""Every node type the orchestrator can start: where its class, config specs and YAML live."""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from roboat_model.paths import package_config


@dataclass(frozen=True)
class NodeType:
    name: str
    package: str
    node_module: str
    node_class: str
    config_module: str
    yaml_file: str

    def load_class(self) -> type:
        return getattr(importlib.import_module(self.node_module), self.node_class)

    def param_specs(self) -> list[Any]:
        return list(importlib.import_module(self.config_module).PARAM_SPECS)

    def default_yaml(self) -> Path:
        return package_config(self.package, self.yaml_file)


NODE_TYPES: dict[str, NodeType] = {
    t.name: t
    for t in (
        NodeType("plant", "roboat_sim", "roboat_sim.plant_node", "PlantNode", "roboat_sim.plant_config", "plant.yaml"),
        NodeType("ekf", "roboat_estimation", "roboat_estimation.ekf_node", "EkfNode",
                 "roboat_estimation.ekf_config", "ekf.yaml"),
        NodeType("leader", "roboat_leader", "roboat_leader.leader_node", "LeaderNode",
                 "roboat_leader.leader_config", "leader.yaml"),
        NodeType("follower", "roboat_follower", "roboat_follower.follower_node", "FollowerNode",
                 "roboat_follower.follower_config", "follower.yaml"),
        NodeType("recorder", "roboat_bringup", "roboat_bringup.recorder_node", "RecorderNode",
                 "roboat_bringup.recorder_config", "recorder.yaml"),
    )
}
