"""A team spread over several hosts (pure but for the local-address check): which part of the run
this host starts (``run --only``), how its processes find the other hosts' (``--peers``), and the
run's shared command key (``--key-file``). docs/deployment.md has the steps for real boats.

    parts = parse_parts(("plant,robots:1-1",), robots=3)   # Parts(plant=True, recorder=False, robots={1})
    hosts = plan_hosts(options, robots=3)                 # ConfigError (one line) on a bad combination

Every host of one run is started with the same scenario, seed, ``--set``s, ``--domain-id`` (a
lease on one host reserves nothing on another) and key file; each writes its own run directory.
The host with ``plant`` starts the run (``/sim/start``, also with ``--plant none``: then it runs no
plant process, it only calls the drivers' service); the host with ``recorder`` writes the bag and
the report.
"""

from __future__ import annotations

import ipaddress
import os
import socket
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from roboat_model.errors import ConfigError
from roboat_runtime import command_auth

PART_NAMES = ("plant", "recorder", "robots:I-J")
# participants one host may hold with static peers: the UDP ports a peer's announcements are sent
# to cover this many participant ids per address (Fast DDS's maxInitialPeersRange; rmw_fastrtps's
# own LOCALHOST setting is 32)
MAX_PARTICIPANTS_PER_HOST = 32


@dataclass(frozen=True)
class Parts:
    """What one host runs of a team: the plant, the recorder, robots (1-based, r1 the leader)."""
    plant: bool
    recorder: bool
    robots: frozenset[int]

    def describe(self) -> str:
        names = [n for n, on in (("plant", self.plant), ("recorder", self.recorder)) if on]
        names += [f"r{k}" for k in sorted(self.robots)]
        return ", ".join(names) or "nothing"


@dataclass(frozen=True)
class Network:
    """The UDP side of the DDS profile across hosts: this host's address (the only interface its
    processes use) and every host's (the initial peers, this one's included)."""
    address: str
    peers: tuple[str, ...]


@dataclass(frozen=True)
class HostPlan:
    parts: Parts | None  # None: the whole team on this host
    network: Network | None  # None: this host only (LOCALHOST discovery, 127.0.0.1)
    key: bytes | None  # the run's command key from --key-file, else None (a new one per run)

    @property
    def starts_run(self) -> bool:
        """This host calls /sim/start (and watches the ground truth): it has the plant part."""
        return self.parts is None or self.parts.plant

    @property
    def records(self) -> bool:
        return self.parts is None or self.parts.recorder

    def local_robots(self, robots: int) -> frozenset[int]:
        return frozenset(range(1, robots + 1)) if self.parts is None else self.parts.robots


def _robot_range(token: str, robots: int) -> range:
    spec = token.removeprefix("robots:")
    first, sep, last = spec.partition("-")
    try:
        i, j = int(first), int(last if sep else first)
    except ValueError:
        raise ConfigError("only", f"{token!r}: expected robots:I-J (1-based robot indices, e.g. robots:2-3)") from None
    if not 1 <= i <= j <= robots:
        raise ConfigError("only", f"{token!r}: need 1 <= I <= J <= {robots} (the team's robots; r1 is the leader)")
    return range(i, j + 1)


def parse_parts(specs: tuple[str, ...], robots: int) -> Parts | None:
    """The parts named by ``--only`` (repeatable, each a comma list); None when none is named."""
    tokens = [t.strip() for spec in specs for t in spec.split(",") if t.strip()]
    if not tokens:
        if specs:
            raise ConfigError("only", "empty: name plant, recorder or robots:I-J")
        return None
    plant = recorder = False
    ids: set[int] = set()
    for token in tokens:
        if token == "plant":
            plant = True
        elif token == "recorder":
            recorder = True
        elif token.startswith("robots:"):
            ids.update(_robot_range(token, robots))
        else:
            raise ConfigError("only", f"unknown part {token!r} (parts: {', '.join(PART_NAMES)})")
    return Parts(plant, recorder, frozenset(ids))


def _parse_address(text: str) -> str:
    try:
        address = ipaddress.IPv4Address(text.strip())
    except ValueError:
        raise ConfigError("peers", f"{text.strip()!r} is not an IPv4 address") from None
    if address.is_loopback or address.is_multicast or address.is_unspecified:
        raise ConfigError("peers", f"{address}: a host's own interface address, not loopback, multicast or 0.0.0.0")
    return str(address)


def is_local_address(address: str) -> bool:
    """True when this host (this network namespace) has ``address`` on one of its interfaces."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        try:
            sock.bind((address, 0))
        except OSError:
            return False
    return True


def plan_network(peers: tuple[str, ...], is_local: Callable[[str], bool] = is_local_address) -> Network | None:
    """``--peers`` (repeatable, each a comma list): every host's address; this host's is the one
    it has. None without ``--peers``."""
    addresses = list(dict.fromkeys(_parse_address(a) for spec in peers for a in spec.split(",") if a.strip()))
    if not addresses:
        if peers:
            raise ConfigError("peers", "empty: list every host's address, this one's included")
        return None
    own = [a for a in addresses if is_local(a)]
    if not own:
        raise ConfigError("peers", f"none of {', '.join(addresses)} is an address of this host: list this host's "
                          "own address too (its processes use that interface only)")
    if len(own) > 1:
        raise ConfigError("peers", f"{', '.join(own)} are all addresses of this host: list one address per host")
    return Network(own[0], tuple(addresses))


def read_key_file(path: str) -> bytes:
    """The run's command key from ``path`` (64 hex digits, as ``roboat keygen`` writes it); the file
    must be readable by its owner only: the key lets its holder command the boats."""
    try:
        info = os.stat(path)
        text = Path(path).read_text().strip()
    except OSError as err:
        raise ConfigError("key_file", f"cannot read {path}: {err.strerror or err}") from None
    if info.st_mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise ConfigError("key_file", f"{path} is readable by others (mode {stat.S_IMODE(info.st_mode):o}): "
                          f"chmod 600 {path}")
    try:
        return command_auth.parse_key(text)
    except ValueError as err:  # an empty file too: "0 bytes" (before, it ran with a key of its own)
        raise ConfigError("key_file", f"{path}: {err}") from None


def write_key_file(path: Path) -> None:
    """A new run key in ``path``, mode 600; an existing file is never overwritten."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as out:
        out.write(command_auth.new_key().hex() + "\n")


def plan_hosts(only: tuple[str, ...], peers: tuple[str, ...], key_file: str, robots: int,
               domain_id: int | None, record: bool, faults: tuple[str, ...],
               is_local: Callable[[str], bool] = is_local_address) -> HostPlan:
    """This host's share of the run; a combination that cannot work is refused with one line."""
    parts = parse_parts(only, robots)
    network = plan_network(peers, is_local)
    key = read_key_file(key_file) if key_file else None
    if parts is not None:
        if network is None:
            raise ConfigError("peers", "--only runs part of a team: list every host's address with --peers "
                              "(docs/deployment.md)")
        if domain_id is None:
            raise ConfigError("domain_id", "--only: give the run's --domain-id on every host (a free id found on "
                              "one host is not reserved on another)")
        if key is None:
            raise ConfigError("key_file", "--only: every host of the run needs the same command key: "
                              "./scripts/roboat keygen FILE, copy FILE to each host, --key-file FILE")
        if faults:
            raise ConfigError("fault", "--fault needs the whole team on one host (the orchestrator kills and "
                              "respawns its own processes)")
        if parts.recorder and not record:
            raise ConfigError("only", "recorder with --no-record: nothing to record")
    return HostPlan(parts, network, key)


def describe(hosts: HostPlan) -> dict[str, Any]:
    """What the run's manifest and the start line say of this host's share."""
    return {"parts": None if hosts.parts is None else hosts.parts.describe(),
            "address": None if hosts.network is None else hosts.network.address,
            "peers": [] if hosts.network is None else list(hosts.network.peers)}



def remote_nodes(team_nodes: list[str], local_nodes: list[str], up: set[str], listed: bool) -> list[str]:
    """The other hosts' nodes (``team_nodes`` but ``local_nodes``) that the graph lists
    (``listed``) or no longer lists (``not listed``), ``up`` being the graph's node names."""
    local = set(local_nodes)
    return [n for n in team_nodes if n not in local and (n in up) == listed]


def left_early(gone: list[str], sim_s: float | None, duration_s: float, end_grace_s: float) -> bool:
    """Other hosts' nodes left before the run's end: their host stopped or lost the network. Near
    the end (``end_grace_s``) it is their normal stop: each host ends once it sees the end."""
    return bool(gone) and (sim_s is None or sim_s < duration_s - end_grace_s)
