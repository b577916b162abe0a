"""One record of an injected fault on ``/roboat/faults`` (contract key ``faults``): what every
injector (the orchestrator, the plant, a robot's command hook, the rogue publisher) publishes when a
fault of its begins, ends or has an outcome. ``roboat_bringup.fault_report`` reads them back from
the bag into ``metrics.json``'s ``faults``."""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue


def fault_status(spec: str, kind: str, robot: int, what: str, sim_time_s: float | None,
                 **values: Any) -> DiagnosticStatus:
    """name = the spec (``kill:2@20``), hardware_id = ``r<k>``, message = what happened; values:
    kind, robot, sim_time_s (when the injector saw it happen; '' if it could not tell) and the
    kind's own figures (e.g. exit, commands)."""
    pairs = {"kind": kind, "robot": robot, "sim_time_s": "" if sim_time_s is None else f"{sim_time_s:.3f}", **values}
    return DiagnosticStatus(level=DiagnosticStatus.WARN, name=spec, message=what, hardware_id=f"r{robot}",
                            values=[KeyValue(key=k, value=str(v)) for k, v in pairs.items()])
