"""The nodes' output on the terminal: every line prefixed ``[process]``, except that during the
start-up identical INFO lines of one node type are folded into one (pure, thread-safe).

A 65-robot team logs the same start-up line from each of its 64 followers; the terminal gets one
``[follower x64] [INFO] paper law, ...`` instead. Only INFO and DEBUG lines in the ROS log format
(``[INFO] [<time>] [<namespace>.<node>]: <message>``) fold, keyed by node type (the logger name's
last part) and message; warnings, errors and any other output pass at once, unfolded. Held lines
come out when the start-up ends (``end_startup``), a line that came only once as it was. The
processes' log files keep every line verbatim: this is the terminal's view only.
"""

from __future__ import annotations

import re
import threading
from dataclasses import dataclass
from typing import IO

# rcutils' default console format: [SEVERITY] [TIME] [LOGGER]: MESSAGE
_ROS_LINE = re.compile(r"^\[(?P<level>[A-Z]+)\] \[[0-9.]+\] \[(?P<logger>[^\]]+)\]: (?P<message>.*)$")
FOLDED_LEVELS = ("INFO", "DEBUG")


def fold_key(line: str) -> tuple[str, str, str] | None:
    """(level, node type, message) of a start-up line that may fold; None for any other line."""
    match = _ROS_LINE.match(line.rstrip("\n"))
    if match is None or match["level"] not in FOLDED_LEVELS:
        return None
    return match["level"], match["logger"].rsplit(".", 1)[-1], match["message"]


@dataclass
class _Held:
    first: str  # the first occurrence, prefixed with its process
    count: int


class NodeEcho:
    """Where the team's processes echo their output lines (``write(process, line)``)."""

    def __init__(self, stream: IO[str]) -> None:
        self.stream = stream
        self._lock = threading.Lock()
        self._starting = True
        self._held: dict[tuple[str, str, str], _Held] = {}  # insertion order: first come, first out

    def write(self, process: str, line: str) -> None:
        if not line.endswith("\n"):
            line += "\n"
        prefixed = f"[{process}] {line}"
        with self._lock:
            key = fold_key(line) if self._starting else None
            if key is None:
                self._emit(prefixed)
            elif key in self._held:
                self._held[key].count += 1
            else:
                self._held[key] = _Held(prefixed, 1)

    def end_startup(self) -> None:
        """Print what was held, one line per node type and message; from now on nothing folds.
        Safe twice."""
        with self._lock:
            self._starting = False
            held, self._held = self._held, {}
            for (level, node_type, message), h in held.items():
                self._emit(h.first if h.count == 1 else f"[{node_type} x{h.count}] [{level}] {message}\n")

    def _emit(self, text: str) -> None:
        try:
            self.stream.write(text)
            self.stream.flush()
        except (OSError, ValueError):  # a closed terminal must not stop the team
            pass
