"""``metrics.json``'s ``faults``: each fault the run injected (the manifest's ``--fault`` specs), with
what its injector recorded on ``/roboat/faults`` in the bag (roboat_runtime.ros.fault_events):
when it happened in simulated time and how (a kill's exit, the commands a nan fault made NaN, ...)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader

from roboat_bringup.faults import kind_of, parse_fault
from roboat_runtime import contract

TOPIC = contract.topic_name("faults")


def recorded_fault_events(bag_dir: Path) -> list[dict[str, Any]]:
    """The bag's fault records in their order: spec, message and values (numbers as numbers)."""
    if not Path(bag_dir).exists():
        return []
    events = []
    with AnyReader([Path(bag_dir)]) as reader:
        wanted = [c for c in reader.connections if c.topic == TOPIC]
        if not wanted:  # rosbags reads every connection for an empty list
            return []
        for conn, _t, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            values = {kv.key: _number(kv.value) for kv in msg.values}
            events.append({"spec": msg.name, "what": msg.message, **values})
    return sorted(events, key=lambda e: (e.get("sim_time_s") if isinstance(e.get("sim_time_s"), float) else -1.0))


def _number(text: str) -> Any:
    """A value's text as a number where it is one (finite: "nan" is the kind, not a number)."""
    for kind in (int, float):
        try:
            value = kind(text)
        except ValueError:
            continue
        if math.isfinite(value):
            return value
    return None if text == "" else text


def fault_metrics(specs: list[str], bag_dir: Path) -> list[dict[str, Any]]:
    """One entry per ``--fault`` spec: kind, robot, its times as given, and its recorded events
    (an empty list: the injector never saw it happen, e.g. the run ended first)."""
    events = recorded_fault_events(bag_dir)
    out = []
    for spec in specs:
        fault = parse_fault(spec)
        times = {k: v for k, v in vars(fault).items() if k.endswith(("_s", "_ms"))}
        mine = [{k: v for k, v in e.items() if k not in ("spec", "robot")} for e in events if e["spec"] == fault.spec]
        out.append({"spec": spec, "kind": kind_of(fault), "robot": fault.robot, **times, "events": mine})
    return out
