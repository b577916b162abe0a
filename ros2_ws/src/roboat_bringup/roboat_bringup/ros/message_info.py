"""Subscription callbacks that get each message with its MessageInfo under either executor.

rclpy decides from a callback's signature whether to pass the MessageInfo (a dict with
``source_timestamp`` and ``received_timestamp``, wall ns): two parameters get it. The
SingleThreadedExecutor then calls ``callback(msg, info)``; Jazzy's EventsExecutor calls
``callback((msg, info))``, one tuple, which a plain two-parameter function cannot take.
:func:`with_message_info` gives rclpy the two-parameter signature and accepts both calls.
"""

from __future__ import annotations

import inspect
from typing import Any, Callable

_TWO = inspect.Signature([
    inspect.Parameter("msg", inspect.Parameter.POSITIONAL_ONLY),
    inspect.Parameter("info", inspect.Parameter.POSITIONAL_ONLY),
])


def with_message_info(callback: Callable[[Any, dict[str, Any]], None]) -> Callable[..., None]:
    def receive(*args: Any) -> None:
        msg, info = args if len(args) == 2 else args[0]
        callback(msg, info)

    receive.__signature__ = _TWO  # type: ignore[attr-defined]
    return receive


def take_pending(subscription: Any) -> list[tuple[Any, dict[str, Any]]]:
    """Every message ``subscription`` still holds, with its info, oldest first. The EventsExecutor
    takes as many messages as the middleware announced; on a loaded machine a recorder that relied
    on that alone fell further and further behind on some topics (its ``/clock`` up to 9.6 s behind
    the others in a 20 s canal65 run, docs/results.md), as if some announcements were lost.
    Taking all a subscription holds whenever one is announced keeps every topic current."""
    pending = []
    while True:
        with subscription.handle:
            taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
        if taken is None:
            return pending
        pending.append(taken)
