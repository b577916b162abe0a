"""Test hosts on one machine: a network namespace per host, each joined by a veth pair to a
"switch" namespace, on private addresses (10.213.S.0/24) that exist only inside them. Nothing
touches the machine's own interfaces, routes or firewall; every DDS packet between the hosts
crosses the veth links.

    with Lab(("plant", "robots", "recorder"), link=LinkCondition(delay_ms=20, loss=0.01)) as lab:
        proc = lab.popen("plant", argv, env)

The switch is a Linux bridge for a clean link, and for an impaired one ``tc netem`` on the
switch's ports when the kernel has it, else the userspace hub ``link_relay.py`` (the same delay
and seeded loss per host-to-host path); ``lab.emulation`` says which. Each host also gets its own
/dev/shm (in the mount namespace ``ip netns exec`` gives each command), as a separate computer
has, so no shared-memory transport can bypass the links.

Names carry the test process's pid (``rb<pid>-...``); ``close()`` (also on failure: a context
manager) stops the processes it started and deletes every namespace, and with them the links.
Namespaces left by a test process that no longer runs (killed with SIGKILL) are deleted at the
next start.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

RELAY = Path(__file__).with_name("link_relay.py")
# a veth hands the relay's packet socket frames whose checksums the sender left to "hardware"
# (tx checksum offload); forwarded raw, the receiver drops them. No ethtool here: its ioctl
# (SIOCETHTOOL, ETHTOOL_STXCSUM = 0) turns the offload off on the host's end of its link.
_TX_CSUM_OFF = (
    "import ctypes, fcntl, socket, struct, sys\n"
    "value = ctypes.create_string_buffer(struct.pack('II', 0x17, 0))\n"
    "request = struct.pack('16sP16x', sys.argv[1].encode(), ctypes.addressof(value))\n"  # struct ifreq
    "sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)\n"
    "fcntl.ioctl(sock.fileno(), 0x8946, request)\n")
PREFIX_RE = re.compile(r"^rb(\d+)-")


@dataclass(frozen=True)
class LinkCondition:
    delay_ms: float = 0.0
    loss: float = 0.0  # fraction per host-to-host path
    seed: int = 1

    @property
    def impaired(self) -> bool:
        return self.delay_ms > 0.0 or self.loss > 0.0

    def describe(self) -> str:
        return "clean" if not self.impaired else f"{self.delay_ms:g} ms, {100 * self.loss:g} % loss"


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=check, timeout=20)


def namespaces_available() -> str | None:
    """None when this machine can make network namespaces and veth pairs; else why not."""
    if os.geteuid() != 0:
        return "network namespaces need root (ip netns add)"
    probe = f"rb{os.getpid()}-probe"
    try:
        made = _ip("netns", "add", probe, check=False)
        if made.returncode != 0:
            return f"ip netns add failed: {made.stderr.strip()}"
        veth = _ip("-n", probe, "link", "add", "rbp0", "type", "veth", "peer", "name", "rbp1", check=False)
        if veth.returncode != 0:
            return f"veth pairs unavailable: {veth.stderr.strip()}"
        return None
    except (OSError, subprocess.SubprocessError) as err:
        return f"ip unavailable: {err}"
    finally:
        subprocess.run(["ip", "netns", "del", probe], capture_output=True, timeout=20)


def netem_available() -> bool:
    """The kernel has sch_netem (tried on a veth inside a namespace of our own)."""
    probe = f"rb{os.getpid()}-netem"
    try:
        _ip("netns", "add", probe)
        _ip("-n", probe, "link", "add", "rbn0", "type", "veth", "peer", "name", "rbn1")
        tried = subprocess.run(["ip", "netns", "exec", probe, "tc", "qdisc", "add", "dev", "rbn0", "root", "netem",
                                "delay", "1ms"], capture_output=True, text=True, timeout=20)
        return tried.returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False
    finally:
        subprocess.run(["ip", "netns", "del", probe], capture_output=True, timeout=20)


def remove_stale_namespaces() -> list[str]:
    """Namespaces of an earlier test process that is gone (its pid no longer runs)."""
    listed = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True, timeout=20).stdout
    removed = []
    for line in listed.splitlines():
        name = line.split()[0] if line.split() else ""
        match = PREFIX_RE.match(name)
        if match and not Path(f"/proc/{match.group(1)}").exists():
            subprocess.run(["ip", "netns", "del", name], capture_output=True, timeout=20)
            removed.append(name)
    return removed


class Lab:
    def __init__(self, hosts: Sequence[str], link: LinkCondition = LinkCondition(), subnet: int = 1,
                 use_netem: bool | None = None) -> None:
        self.prefix = f"rb{os.getpid()}"
        self.hosts = list(hosts)
        self.link = link
        self.addresses = {h: f"10.213.{subnet}.{i + 1}" for i, h in enumerate(self.hosts)}
        self.switch = f"{self.prefix}-sw{subnet}"
        self._namespaces: list[str] = []
        self._processes: list[subprocess.Popen] = []
        self._relay: subprocess.Popen | None = None
        self.relay_counts: dict[str, int] | None = None
        self._subnet = subnet
        self._use_netem = use_netem
        self.emulation = "Linux bridge"

    def ns(self, host: str) -> str:
        return f"{self.prefix}-{host}{self._subnet}"

    def __enter__(self) -> "Lab":
        try:
            self._build()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _add_ns(self, name: str) -> None:
        _ip("netns", "add", name)
        self._namespaces.append(name)
        _ip("-n", name, "link", "set", "lo", "up")

    def _build(self) -> None:
        remove_stale_namespaces()
        self._add_ns(self.switch)
        ports = []
        for i, host in enumerate(self.hosts):
            self._add_ns(self.ns(host))
            host_end, switch_end = f"{self.prefix}h{self._subnet}{i}", f"{self.prefix}s{self._subnet}{i}"
            # made inside the switch namespace, one end then moved: nothing appears on this machine's own
            _ip("-n", self.switch, "link", "add", host_end, "type", "veth", "peer", "name", switch_end)
            _ip("-n", self.switch, "link", "set", host_end, "netns", self.ns(host))
            _ip("-n", self.ns(host), "addr", "add", f"{self.addresses[host]}/24", "dev", host_end)
            _ip("-n", self.ns(host), "link", "set", host_end, "up")
            _ip("-n", self.switch, "link", "set", switch_end, "up", "promisc", "on")
            ports.append(switch_end)
        netem = self.link.impaired and (netem_available() if self._use_netem is None else self._use_netem)
        if not self.link.impaired or netem:
            _ip("-n", self.switch, "link", "add", "br0", "type", "bridge")
            for port in ports:
                _ip("-n", self.switch, "link", "set", port, "master", "br0")
            _ip("-n", self.switch, "link", "set", "br0", "up")
            if netem:  # on each switch port's egress: a frame to a host crosses one of them
                for port in ports:
                    subprocess.run(["ip", "netns", "exec", self.switch, "tc", "qdisc", "add", "dev", port, "root",
                                    "netem", "delay", f"{self.link.delay_ms}ms", "loss", f"{100 * self.link.loss}%"],
                                   check=True, capture_output=True, timeout=20)
                self.emulation = "tc netem on a Linux bridge"
            return
        self.emulation = "userspace relay (tests/multihost/link_relay.py; no sch_netem in this kernel)"
        for i, host in enumerate(self.hosts):
            subprocess.run(["ip", "netns", "exec", self.ns(host), sys.executable, "-c", _TX_CSUM_OFF,
                            f"{self.prefix}h{self._subnet}{i}"], check=True, capture_output=True, timeout=20)
        self._relay = subprocess.Popen(
            ["ip", "netns", "exec", self.switch, sys.executable, str(RELAY), "--delay-ms", str(self.link.delay_ms),
             "--loss", str(self.link.loss), "--seed", str(self.link.seed), *ports],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
        assert self._relay.stdout is not None
        line = self._relay.stdout.readline()
        if "ready" not in line:
            raise RuntimeError(f"link relay did not start: {line}{self._relay.stdout.read()}")

    def popen(self, host: str, argv: Sequence[str], env: dict[str, str], log_path: Path) -> subprocess.Popen:
        """``argv`` on ``host``: in its network namespace, with a /dev/shm of its own."""
        log = open(log_path, "w")
        wrapped = ["ip", "netns", "exec", self.ns(host), "sh", "-c",
                   'mount -t tmpfs -o size=1g,mode=1777 tmpfs /dev/shm && exec "$@"', "sh", *argv]
        proc = subprocess.Popen(wrapped, env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
        log.close()
        self._processes.append(proc)
        return proc

    def link_bytes(self) -> dict[str, int]:
        """Bytes each host sent on its link (its veth end's tx counter)."""
        counts = {}
        for i, host in enumerate(self.hosts):
            path = f"/sys/class/net/{self.prefix}h{self._subnet}{i}/statistics/tx_bytes"
            out = subprocess.run(["ip", "netns", "exec", self.ns(host), "cat", path], capture_output=True,
                                 text=True, timeout=20).stdout.strip()
            counts[host] = int(out or 0)
        return counts

    def udp_errors(self) -> dict[str, dict[str, int]]:
        """Each host's kernel UDP counters of datagrams it could not take or send (/proc/net/snmp:
        InErrors, RcvbufErrors, SndbufErrors): a full socket buffer, which DDS's reliable
        protocol must then repair."""
        counts = {}
        for host in self.hosts:
            text = subprocess.run(["ip", "netns", "exec", self.ns(host), "cat", "/proc/net/snmp"], capture_output=True,
                                  text=True, timeout=20).stdout
            rows = [line.split()[1:] for line in text.splitlines() if line.startswith("Udp:")]
            table = dict(zip(rows[0], map(int, rows[1]))) if len(rows) >= 2 else {}
            counts[host] = {k: table.get(k, 0) for k in ("InErrors", "RcvbufErrors", "SndbufErrors")}
        return counts

    def close(self) -> None:
        for proc in self._processes:
            if proc.poll() is None:
                try:
                    os.killpg(proc.pid, signal.SIGINT)
                    proc.wait(timeout=40)
                except (ProcessLookupError, subprocess.TimeoutExpired):
                    try:
                        os.killpg(proc.pid, signal.SIGKILL)
                    except ProcessLookupError:
                        pass
                    proc.wait(timeout=10)
        if self._relay is not None and self._relay.poll() is None:
            os.killpg(self._relay.pid, signal.SIGTERM)
            try:
                out, _ = self._relay.communicate(timeout=10)
                last = [ln for ln in out.splitlines() if ln.startswith("{")]
                self.relay_counts = json.loads(last[-1]) if last else None
            except subprocess.TimeoutExpired:
                os.killpg(self._relay.pid, signal.SIGKILL)
                self._relay.wait(timeout=10)
        for name in reversed(self._namespaces):
            subprocess.run(["ip", "netns", "del", name], capture_output=True, timeout=20)
        self._namespaces.clear()


def wait_all(procs: dict[str, subprocess.Popen], timeout_s: float) -> dict[str, int | None]:
    """Each process's exit code once all have ended, None for one still running at ``timeout_s``."""
    end = time.monotonic() + timeout_s
    codes: dict[str, int | None] = {}
    for name, proc in procs.items():
        try:
            codes[name] = proc.wait(timeout=max(0.1, end - time.monotonic()))
        except subprocess.TimeoutExpired:
            codes[name] = None
    return codes
