"""A foreign publisher on one robot's command topic (``run --fault rogue:ROBOT@T1-T2``).

    python -m roboat_testbed.fault_rogue_node --robot 2 --from 5 --to 15 --spec rogue:2@5-15

From simulated time T1 to T2 (its node clock under use_sim_time, i.e. the plant's /clock) it
publishes on ``/r<k>/thrusters/command``, once per control period and stamped with the current
/clock, commands whose efforts are alternately NaN and 1e6 N: what a buggy or hostile process on
the same domain would send. It records the start and the end of its window on ``/roboat/faults``
(with how many commands of each kind it sent) and then idles until it is stopped. The orchestrator
starts it with the team's environment (the run's domain, LOCALHOST discovery), so nothing leaves
the machine.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from rclpy.parameter import Parameter

from roboat_runtime.contract import THRUSTER_NAMES
from roboat_runtime.ros.convert import thrust_command_msg
from roboat_runtime.ros.fault_events import fault_status
from roboat_runtime.ros.node import ContractNode
from roboat_runtime.ros.runner import run_nodes

HUGE_N = 1e6
PERIOD_S = 0.1  # the team's default control period; a rogue need not know the team's


class RogueNode(ContractNode):
    def __init__(self, robot: int, t0_s: float, t1_s: float, spec: str, **kwargs: Any) -> None:
        super().__init__("fault_rogue", namespace="", parameter_overrides=[Parameter("use_sim_time", value=True)],
                         **kwargs)
        self.robot, self.t0_s, self.t1_s, self.spec = robot, t0_s, t1_s, spec
        self._command = self.contract_publisher("thrust_command", robot_index=robot)
        self._events = self.contract_publisher("faults")
        self._frame = f"r{robot}/base_link"
        self.sent = {"nan": 0, "huge": 0}
        self._state = 0  # 0 before its window, 1 inside, 2 after
        self.create_timer(PERIOD_S, self._on_tick)  # on simulated time: it ticks as /clock advances

    def _on_tick(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        t_s = now_ns * 1e-9
        if self._state == 0 and t_s >= self.t0_s:
            self._state = 1
            self._events.publish(fault_status(self.spec, "rogue", self.robot, "a foreign publisher sends NaN and "
                                              f"{HUGE_N:g} N commands on {self._command.topic_name}", t_s))
        if self._state == 1 and t_s >= self.t1_s:
            self._state = 2
            self._events.publish(fault_status(self.spec, "rogue", self.robot, f"the foreign publisher stopped: "
                                              f"{self.sent['nan']} NaN and {self.sent['huge']} {HUGE_N:g} N commands",
                                              t_s, nan_commands=self.sent["nan"], huge_commands=self.sent["huge"]))
        if self._state != 1:
            return
        kind = "nan" if (self.sent["nan"] + self.sent["huge"]) % 2 == 0 else "huge"
        effort = math.nan if kind == "nan" else HUGE_N
        self._command.publish(thrust_command_msg(now_ns, self._frame, [effort] * len(THRUSTER_NAMES)))
        self.sent[kind] += 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="fault_rogue", description=__doc__.split("\n")[0])
    parser.add_argument("--robot", type=int, required=True)
    parser.add_argument("--from", dest="t0_s", type=float, required=True, help="simulated time [s]")
    parser.add_argument("--to", dest="t1_s", type=float, required=True, help="simulated time [s]")
    parser.add_argument("--spec", default="", help="the --fault spec, for the record")
    args = parser.parse_args(argv)
    spec = args.spec or f"rogue:{args.robot}@{args.t0_s:g}-{args.t1_s:g}"
    return run_nodes([lambda: RogueNode(args.robot, args.t0_s, args.t1_s, spec)], f"rogue-r{args.robot}",
                     args=["fault_rogue"], executor="events")


if __name__ == "__main__":
    sys.exit(main())
