"""The bag's two times of a recorded message, from the middleware's timestamps (pure).

DDS stamps every sample twice on the machine's wall clock: when the sender wrote it
(``source_timestamp``) and when the recorder's participant received it (``received_timestamp``).
A bag's ``log_time`` is the time of reception and its ``publish_time`` the time of sending, both on
the bag's clock:

* **realtime runs**: the bag's clock is the wall clock, so they are the two timestamps as they are;
  their difference is the transport's latency;
* **simulated time**: the bag's clock is the plant's ``/clock``. A wall time maps to the simulated
  time of the last ``/clock`` the plant had sent by then (:meth:`BagClock.on_clock` is given each
  ``/clock`` with its source timestamp). The plant sends a period's samples, stamped up to the
  period's end, just before that period's ``/clock``, and the robots answer a period's samples
  before the recorder may have that ``/clock`` (a sample can overtake it): a header stamp at most
  two control periods ahead of the time of sending is taken as the publish time (one further
  ahead, e.g. a wall-clock stamp in a simulated run, is the sender's claim, not the bag's clock).
  In lockstep a period is one instant of simulated time, so a
  message sent and received within it has equal times, which equal its header stamp; they differ
  by the periods that passed between its sending and its reception.

Times come from when things happened, not from when the recorder got round to a message: a
recorder seconds behind on a loaded machine still writes the times it would have written idle.
"""

from __future__ import annotations

import struct
from bisect import bisect_right

STAMP_LEAD_PERIODS = 2
_CDR_LE = b"\x00\x01"
_STAMP = struct.Struct("<iI")


class BagClock:
    def __init__(self, sim_time: bool, period_ns: int = 0) -> None:
        """``period_ns``: the team's control period; a header stamp up to two of them ahead of the
        time of sending is the publish time."""
        self.sim_time = sim_time
        self.period_ns = int(period_ns)
        self._wall_ns: list[int] = []  # source timestamps of the /clock messages taken, increasing
        self._sim_ns: list[int] = []  # ... and their simulated times, never decreasing

    def on_clock(self, source_wall_ns: int, sim_ns: int) -> None:
        """A ``/clock`` sent at ``source_wall_ns``. One that goes back in either time (another
        publisher's, or one taken out of order) changes nothing: the bag's times never decrease."""
        if self._wall_ns and (source_wall_ns < self._wall_ns[-1] or sim_ns < self._sim_ns[-1]):
            return
        self._wall_ns.append(int(source_wall_ns))
        self._sim_ns.append(int(sim_ns))

    def at(self, wall_ns: int) -> int:
        """The bag's time at ``wall_ns``."""
        if not self.sim_time:
            return int(wall_ns)
        i = bisect_right(self._wall_ns, wall_ns)
        return self._sim_ns[i - 1] if i else 0

    def times(self, source_wall_ns: int, received_wall_ns: int, stamp_ns: int | None = None) -> tuple[int, int]:
        """(log_time, publish_time) of a message whose header stamp, if it has one, is
        ``stamp_ns``; a reception before the sending (another machine's clock) is taken as the
        sending."""
        publish = self.at(source_wall_ns)
        if self.sim_time and stamp_ns is not None and publish < stamp_ns <= publish + STAMP_LEAD_PERIODS * self.period_ns:
            publish = stamp_ns
        return max(self.at(received_wall_ns), publish), publish


def leading_stamp_ns(data: bytes) -> int | None:
    """The stamp [ns] a little-endian CDR message starts with (a std_msgs/Header first); None if there is none to read or it is not a valid time."""
    if data[:2] != _CDR_LE or len(data) < 12:
        return None
    sec, nanosec = _STAMP.unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec if sec >= 0 and nanosec < 1_000_000_000 else None
