"""roboat_runtime.diagnostics.Status -> diagnostic_msgs: the one converter every node publishes with.

Each status becomes a DiagnosticStatus named ``"<node name>: <concern>"`` (the run report and the
tests find a node's concern by that name).
"""

from __future__ import annotations

from typing import Iterable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from roboat_runtime.diagnostics import Status
from roboat_runtime.ros.convert import ns_to_stamp


def diagnostic_status(status: Status, node_name: str, hardware_id: str) -> DiagnosticStatus:
    """``hardware_id`` applies unless the status names its own."""
    return DiagnosticStatus(
        level=bytes([int(status.level)]), name=f"{node_name}: {status.concern}", message=status.message,
        hardware_id=status.hardware_id or hardware_id,
        values=[KeyValue(key=key, value=text) for key, text in status.values],
    )


def diagnostic_array(statuses: Iterable[Status], node_name: str, hardware_id: str, stamp_ns: int) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.status = [diagnostic_status(s, node_name, hardware_id) for s in statuses]
    return msg
