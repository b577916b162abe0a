"""One run of parallel3 over three test hosts (network namespaces, netns_lab): the plant and the
leader on ``plant``, the followers on ``robots``, the recorder on ``recorder``, each host's
orchestrator started with ``run --only`` as docs/deployment.md says; and the same run on one
host to compare with. Used by test_netns_team.py, and from the command line for the results
table (docs/results.md):

    bash -c 'source scripts/lib/env.sh; roboat_env; python tests/multihost/hostkit.py \\
        --delay-ms 20 --loss 0.01 --mode realtime --duration 30 --out /tmp/hosts/rt-impaired'
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from netns_lab import Lab, LinkCondition, wait_all  # noqa: E402

from roboat_bringup.drops import count_drops  # noqa: E402
from roboat_bringup.hosts import write_key_file  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
# which host runs which part of parallel3 (r1 is the leader)
PARTS = {"plant": "plant,robots:1-1", "robots": "robots:2-3", "recorder": "recorder"}
RUN_TIMEOUT_S = 400.0


@dataclass
class HostsRun:
    out: Path
    link: str  # the condition and how it was emulated
    codes: dict[str, int | None]
    metrics: dict[str, Any]
    dropped: int | None
    drops_by_topic: dict[str, int]
    link_bytes: dict[str, int] = field(default_factory=dict)
    relay_counts: dict[str, int] | None = None
    wall_s: float = 0.0
    udp_errors: dict[str, dict[str, int]] = field(default_factory=dict)

    def run_dir(self, host: str) -> Path:
        return self.out / host

    def log(self, host: str) -> str:
        path = self.out / f"{host}.out"
        return path.read_text()[-4000:] if path.exists() else ""


def _common_args(scenario: str, seed: int, duration_s: float, mode: str, extra: tuple[str, ...]) -> list[str]:
    return ["--scenario", scenario, "--seed", str(seed), "--duration", str(duration_s), "--mode", mode, "--quiet",
            *extra]


def run_one_host(out: Path, scenario: str = "parallel3", seed: int = 1, duration_s: float = 6.0,
                 mode: str = "lockstep", extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """The same run on this host (loopback, LOCALHOST discovery): its metrics.json."""
    argv = [sys.executable, "-m", "roboat_bringup", "run", *_common_args(scenario, seed, duration_s, mode, extra),
            "--out", str(out)]
    env = dict(os.environ)
    env.pop("ROS_DOMAIN_ID", None)  # a free domain of its own
    done = subprocess.run(argv, cwd=REPO, env=env, capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
    (out.parent / f"{out.name}.out").write_text(done.stdout + done.stderr)
    if done.returncode != 0:
        raise AssertionError(f"one-host run exited {done.returncode}: {(done.stdout + done.stderr)[-3000:]}")
    return json.loads((out / "metrics.json").read_text())


def run_over_hosts(out: Path, link: LinkCondition = LinkCondition(), domain_id: int = 42,
                   scenario: str = "parallel3", seed: int = 1, duration_s: float = 6.0, mode: str = "lockstep",
                   extra: tuple[str, ...] = (), subnet: int = 1) -> HostsRun:
    """Three hosts, one orchestrator each, the same scenario, seed, key file and domain."""
    out.mkdir(parents=True, exist_ok=True)
    key = out / "run.key"
    if not key.exists():
        write_key_file(key)
    with Lab(tuple(PARTS), link=link, subnet=subnet) as lab:
        peers = ",".join(lab.addresses.values())
        procs = {}
        started = time.monotonic()
        for host, parts in PARTS.items():
            env = dict(os.environ, ROBOAT_DOMAIN_LOCK_DIR=str(out / f"{host}.locks"))
            argv = [sys.executable, "-m", "roboat_bringup", "run",
                    *_common_args(scenario, seed, duration_s, mode, extra), "--only", parts, "--peers", peers, "--domain-id", str(domain_id), "--key-file", str(key),
                    "--out", str(out / host)]
            procs[host] = lab.popen(host, argv, env, out / f"{host}.out")
        codes = wait_all(procs, RUN_TIMEOUT_S)
        wall_s = time.monotonic() - started
        link_bytes = lab.link_bytes()
        udp_errors = lab.udp_errors()
        description = f"{link.describe()} ({lab.emulation})"
    metrics_path = out / "recorder" / "metrics.json"
    metrics = json.loads(metrics_path.read_text()) if metrics_path.exists() else {}
    dropped, detail = count_drops(*(out / host / "stats" for host in ("recorder", "plant", "robots")))
    return HostsRun(out, description, codes, metrics, dropped, detail, link_bytes, lab.relay_counts, wall_s,
                    udp_errors)


def main() -> int:
    parser = argparse.ArgumentParser(description="parallel3 over three test hosts (needs root)")
    parser.add_argument("--delay-ms", type=float, default=0.0)
    parser.add_argument("--loss", type=float, default=0.0)
    parser.add_argument("--mode", default="lockstep")
    parser.add_argument("--duration", type=float, default=6.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--one-host", action="store_true", help="the same run on this host only")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    keys = ("position_rms_m", "heading_rms_deg", "messages_recorded", "messages_dropped", "rtf")
    if args.one_host:
        metrics = run_one_host(args.out, seed=args.seed, duration_s=args.duration, mode=args.mode)
        print(json.dumps({"link": "one host (loopback)", **{k: metrics.get(k) for k in keys}}))
        return 0
    run = run_over_hosts(args.out, LinkCondition(args.delay_ms, args.loss, args.seed), seed=args.seed,
                         duration_s=args.duration, mode=args.mode)
    print(json.dumps({"link": run.link, "exit": run.codes, **{k: run.metrics.get(k) for k in keys},
                      "messages_dropped": run.dropped, "drops_by_topic": run.drops_by_topic, "relay": run.relay_counts,
                      "udp_errors": run.udp_errors, "wall_s": round(run.wall_s, 1)}))
    return 0 if all(code == 0 for code in run.codes.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
