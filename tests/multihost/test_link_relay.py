"""The test hosts' impaired link does what it says: UDP datagrams from one namespace to another
arrive no sooner than the delay, and about the fraction asked for is lost (netns_lab's relay, or
tc netem where the kernel has it). Also: the skip reason where namespaces cannot be made."""

from __future__ import annotations

import json
import os
import sys

import pytest

import netns_lab
from netns_lab import Lab, LinkCondition, namespaces_available

UNAVAILABLE = namespaces_available()
SENT = 1000

RECEIVER = """
import json, socket, struct, sys, time
sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
sock.bind((sys.argv[1], 15000))
sock.settimeout(3.0)
delays = []
try:
    while True:
        data = sock.recv(64)
        delays.append(time.monotonic() - struct.unpack("d", data[:8])[0])
except socket.timeout:
    pass
print(json.dumps({"received": len(delays), "delays_ms": sorted(1e3 * d for d in delays)}))
"""

SENDER = """
import socket, struct, sys, time
sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
time.sleep(1.0)  # the receiver binds first
for _ in range(int(sys.argv[2])):
    sock.sendto(struct.pack("d", time.monotonic()) + bytes(24), (sys.argv[1], 15000))
    time.sleep(0.002)
"""


@pytest.mark.skipif(UNAVAILABLE is not None, reason=f"no test hosts: {UNAVAILABLE}")
def test_datagrams_are_delayed_and_a_seeded_fraction_lost(tmp_path) -> None:
    link = LinkCondition(delay_ms=20.0, loss=0.05, seed=3)
    with Lab(("a", "b"), link=link, subnet=7) as lab:
        receiver = lab.popen("b", [sys.executable, "-c", RECEIVER, lab.addresses["b"]], dict(os.environ),
                             tmp_path / "b.out")
        sender = lab.popen("a", [sys.executable, "-c", SENDER, lab.addresses["b"], str(SENT)], dict(os.environ),
                           tmp_path / "a.out")
        assert sender.wait(timeout=60) == 0 and receiver.wait(timeout=60) == 0
        emulation = lab.emulation
    result = json.loads((tmp_path / "b.out").read_text().strip().splitlines()[-1])
    delays = result["delays_ms"]
    # ARP goes through the same link first, so the first datagram may wait for it
    assert min(delays) >= 20.0, (emulation, delays[:5])
    assert delays[len(delays) // 2] < 20.0 + 15.0, (emulation, delays[len(delays) // 2])
    lost = 1.0 - result["received"] / SENT
    # 5 % of 1000: 50 +- 7 (binomial); 3 standard deviations either side
    assert 0.029 <= lost <= 0.071, (emulation, lost)


def test_no_root_is_a_stated_skip_reason(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(netns_lab.os, "geteuid", lambda: 1000)
    assert namespaces_available() == "network namespaces need root (ip netns add)"
