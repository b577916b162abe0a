"""A userspace netem-equivalent hub: forwards every Ethernet frame (ARP too) that arrives on one
of its ports to all the others, after a fixed delay, dropping a seeded fraction. For kernels
without ``sch_netem`` (``tc qdisc ... netem``: "Specified qdisc kind is unknown").

    python link_relay.py --delay-ms 20 --loss 0.01 --seed 1 PORT...   # in the switch namespace

Each port is one switch-side end of a veth pair; an AF_PACKET socket per port sees every frame its
host sends. A frame goes to every other port (a hub: a handful of hosts, no MAC learning needed),
each copy delayed by ``delay`` and lost with probability ``loss``, drawn independently: one
host-to-host path has the delay and the loss of ``tc qdisc add dev IF root netem delay D loss L``
on the sender's interface. Counts go to stdout as one JSON line on SIGTERM or SIGINT. Stdlib only.
"""

from __future__ import annotations

import argparse
import heapq
import json
import random
import select
import signal
import socket
import sys
import time

ETH_P_ALL = 0x0003
PACKET_OUTGOING = 4  # sll_pkttype of a frame this socket's own interface sent: our own copies
MAX_FRAME_BYTES = 65536


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--delay-ms", type=float, default=0.0)
    parser.add_argument("--loss", type=float, default=0.0, help="fraction of frames lost per copy, 0..1")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("ports", nargs="+")
    args = parser.parse_args(argv)
    if not 0.0 <= args.loss < 1.0 or args.delay_ms < 0.0:
        print("link_relay: need 0 <= loss < 1 and delay >= 0", file=sys.stderr)
        return 2
    rng = random.Random(args.seed)
    socks = {}
    for port in args.ports:
        sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        sock.bind((port, 0))
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 * 1024 * 1024)
        sock.setblocking(False)
        socks[sock.fileno()] = (port, sock)
    delay_s = args.delay_ms / 1000.0
    queue: list[tuple[float, int, socket.socket, bytes]] = []  # (due, order, out socket, frame)
    counts = {"received": 0, "forwarded": 0, "lost": 0, "send_errors": 0}
    order = 0
    stopping = False

    def stop(_signum: int, _frame: object) -> None:
        nonlocal stopping
        stopping = True

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    print("link_relay: ready", flush=True)
    while not stopping:
        now = time.monotonic()
        while queue and queue[0][0] <= now:
            _, _, out, frame = heapq.heappop(queue)
            try:
                out.send(frame)
                counts["forwarded"] += 1
            except OSError:
                counts["send_errors"] += 1
        timeout = max(0.0, queue[0][0] - now) if queue else 0.2
        try:
            ready, _, _ = select.select(list(socks), [], [], timeout)
        except InterruptedError:
            continue
        for fd in ready:
            port, sock = socks[fd]
            while True:
                try:
                    frame, address = sock.recvfrom(MAX_FRAME_BYTES)
                except BlockingIOError:
                    break
                if address[2] == PACKET_OUTGOING:
                    continue
                counts["received"] += 1
                due = time.monotonic() + delay_s
                for other_fd, (other, out) in socks.items():
                    if other_fd == fd:
                        continue
                    if args.loss > 0.0 and rng.random() < args.loss:
                        counts["lost"] += 1
                        continue
                    order += 1
                    heapq.heappush(queue, (due, order, out, frame))
    print(json.dumps(counts), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
