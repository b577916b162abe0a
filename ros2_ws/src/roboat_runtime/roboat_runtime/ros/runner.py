"""Process entry point for one or several nodes: init, build, spin, stop cleanly.

* A bad configuration (ConfigError while building) prints one line and exits 2, before any node
  spins.
* SIGINT and SIGTERM stop the spin loop; every node's ``on_shutdown`` runs, nodes are destroyed,
  the context shuts down, exit 0. A second signal during shutdown does not stop the clean-up
  (safe twice); SIGTERM then dumps every thread's stack to stderr, so a process the orchestrator
  has to kill has said in its log where its shutdown hung. ``<stats dir>/<process>.cleanup.json``
  (the exit code it is about to return) marks the clean-up as done before DDS is torn down.
* DDS teardown (the executor's shutdown, the nodes' destruction, the context's shutdown) is
  bounded: it has nothing left to deliver, so when it takes longer than ``TEARDOWN_MAX_S`` the
  process says so and exits with its clean-up's code without it, rather than wait for the
  orchestrator's SIGKILL (teardown can block in the middleware, e.g. on a loaded machine).
* An exception in a callback ends the process with exit 1 after the same clean-up.
"""

from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
import time
import traceback
from typing import Callable, Sequence

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from roboat_model.errors import ConfigError
from roboat_runtime.paramspec import ParamSpec
from roboat_runtime.run_stats import STACK_DUMP_SIGNAL, write_cleanup_marker, write_stats

EXECUTORS = ("single", "events")

NodeBuilder = Callable[[], Node]


def make_executor(kind: str):
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    return SingleThreadedExecutor()


def run_nodes(
    builders: Sequence[NodeBuilder],
    process_name: str,
    args: Sequence[str] | None = None,
    executor: str = "single",
) -> int:
    rclpy.init(args=list(args) if args is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    register_stack_dump()
    stop = threading.Event()

    def on_signal(signum: int, _frame: object) -> None:
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    nodes: list[Node] = []
    ex = None
    code = 0
    try:
        for build in builders:
            nodes.append(build())
    except ConfigError as err:
        print(f"{process_name}: configuration error: {err}", file=sys.stderr, flush=True)
        code = 2
    except Exception:  # noqa: BLE001 - any failure to build is fatal, reported once
        traceback.print_exc()
        code = 1
    if code == 0:
        ex = make_executor(executor)
        for node in nodes:
            ex.add_node(node)
        try:
            while not stop.is_set() and rclpy.ok():
                ex.spin_once(timeout_sec=0.1)
        except Exception:  # noqa: BLE001 - a callback crashed: report, clean up, exit 1
            traceback.print_exc()
            code = 1
        finally:
            guard_clean_up()
        if code == 0:
            drain(ex, nodes)
    for node in nodes:
        try:
            getattr(node, "on_shutdown", lambda: None)()
        except Exception:  # noqa: BLE001
            traceback.print_exc()
            code = code or 1
    for node in nodes:
        if code == 0 and hasattr(node, "flush_publishers"):
            node.flush_publishers()
    write_publish_counts(nodes, process_name)
    # What is left is DDS teardown: a process killed after this marker has delivered its data.
    write_cleanup_marker(process_name, code)
    tear_down(ex, nodes, process_name, code)
    return code


TEARDOWN_MAX_S = 2.0


def tear_down(ex, nodes: Sequence[Node], process_name: str, code: int) -> None:
    """Shut the executor down, destroy the nodes, shut the context down; past ``TEARDOWN_MAX_S``
    exit with ``code`` without waiting for it (everything was delivered before the marker)."""

    def work() -> None:
        if ex is not None:
            ex.shutdown(timeout_sec=TEARDOWN_MAX_S)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()

    worker = threading.Thread(target=work, name="dds-teardown", daemon=True)
    worker.start()
    worker.join(TEARDOWN_MAX_S)
    if worker.is_alive():
        print(f"{process_name}: DDS teardown took longer than {TEARDOWN_MAX_S:g} s; exiting without it "
              "(its data was delivered before)", file=sys.stderr, flush=True)
        sys.stdout.flush()
        os._exit(code)


def register_stack_dump() -> None:
    try:
        faulthandler.register(STACK_DUMP_SIGNAL, file=sys.stderr, all_threads=True, chain=False)
    except (AttributeError, ValueError, OSError):  # a stderr without a file descriptor (embedded use)
        pass


def guard_clean_up() -> None:
    """From here on the clean-up runs to its end: SIGINT is ignored, and SIGTERM (the
    orchestrator's next step when SIGINT did not end us in time) only dumps every thread's stack
    to stderr, the process's log, before SIGKILL comes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        faulthandler.register(signal.SIGTERM, file=sys.stderr, all_threads=True, chain=False)
    except (AttributeError, ValueError, OSError):  # a stderr without a file descriptor (embedded use)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)


DRAIN_IDLE_S = 0.5  # a node that wants draining is done when it got nothing for this long
DRAIN_MAX_S = 10.0


def drain(ex, nodes: Sequence[Node]) -> None:
    """After a stop request, keep spinning while a node that asks for it (``drain_progress()``, a
    counter of work done, e.g. the recorder's messages written) still receives: what was already
    sent before the publishers stopped is not lost."""
    counters = [n for n in nodes if hasattr(n, "drain_progress")]
    if not counters:
        return
    deadline = time.monotonic() + DRAIN_MAX_S
    last = [n.drain_progress() for n in counters]
    idle_since = time.monotonic()
    while time.monotonic() < deadline and time.monotonic() - idle_since < DRAIN_IDLE_S and rclpy.ok():
        try:
            ex.spin_once(timeout_sec=0.05)
        except Exception:  # noqa: BLE001 - draining is best effort
            traceback.print_exc()
            return
        now = [n.drain_progress() for n in counters]
        if now != last:
            last, idle_since = now, time.monotonic()


def write_publish_counts(nodes: Sequence[Node], process_name: str) -> None:
    """``<stats dir>/<process>.published.json``: {topic: messages published} over the process's
    nodes (ContractNode counts every contract publisher); the recorder's count is compared to it."""
    totals: dict[str, int] = {}
    for node in nodes:
        for topic_name, count in getattr(node, "published", {}).items():
            totals[topic_name] = totals.get(topic_name, 0) + int(count)
    write_stats(f"{process_name}.published", totals)


def main_single(builder: NodeBuilder, process_name: str, executor: str = "single",
                specs: Sequence[ParamSpec] = ()) -> None:
    """A node module's ``main`` (``python -m PKG.NODE [--ros-args ...]`` or its console script):
    ``-h`` / ``--help`` before ``--ros-args`` prints the usage and the node's parameters; else the
    node runs until SIGINT or SIGTERM."""
    if wants_help(sys.argv[1:]):
        print(usage_text(builder, specs))
        sys.exit(0)
    sys.exit(run_nodes([builder], process_name, executor=executor))


def wants_help(argv: Sequence[str]) -> bool:
    """``-h`` or ``--help`` among the arguments before ``--ros-args`` (after it they are ROS's)."""
    own = list(argv)[: list(argv).index("--ros-args")] if "--ros-args" in argv else list(argv)
    return "-h" in own or "--help" in own


def usage_text(builder: NodeBuilder, specs: Sequence[ParamSpec]) -> str:
    module = getattr(builder, "__module__", "")
    doc = (getattr(sys.modules.get(module), "__doc__", None) or "").strip().splitlines()
    if module == "__main__":  # python -m PKG.NODE: the module's own name is its spec's
        spec = getattr(sys.modules["__main__"], "__spec__", None)
        module = spec.name if spec is not None else os.path.basename(sys.argv[0])
    lines = [f"usage: python -m {module} [--ros-args [-r __ns:=/NAMESPACE] [--params-file FILE] [-p NAME:=VALUE] ...]",
             "", *doc[:1], "", "Stops on SIGINT or SIGTERM. Parameters (name, default: what):"]
    lines += [f"  {s.name} = {s.default!r}: {s.describe()}" for s in specs]
    return "\n".join(lines)
