"""A team over three hosts (network namespaces joined by veth links, netns_lab): the plant and the
leader on one, the followers on another, the recorder on a third, each host's orchestrator
started with ``run --only``, static unicast peers, one key file and domain. Lockstep is
deterministic, so the run over hosts must track exactly as the same seed on one host, record the
same messages, and lose none; with 20 ms delay and 1 % loss on the links it still must finish,
lose nothing and track within 2x of one host (lockstep: the link costs time, not tracking; the
real-time figures are in docs/results.md).

Skipped, with the reason, where network namespaces cannot be made (not root, no ``ip netns``).
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

from hostkit import PARTS, HostsRun, run_one_host, run_over_hosts
from netns_lab import LinkCondition, namespaces_available

from roboat_bringup.bag.repair import is_complete
from roboat_bringup.bag_info import read_info

UNAVAILABLE = namespaces_available()
pytestmark = pytest.mark.skipif(UNAVAILABLE is not None, reason=f"no test hosts: {UNAVAILABLE}")

DURATION_S = 8.0
# without parallel3's 20.6 s identification manoeuvre: the impaired lockstep run's rtf is about 1,
# and the tier's CI time stays under 3 minutes
EXTRA = ("--set", "follower.identification=none")
# topics published on wall-clock timers or at start-up: their counts depend on how long the team
# took to come up, not on the run
WALL_CLOCK_TOPICS = {"/diagnostics", "/roboat/publisher_matches", "/rosout"}
IMPAIRED = LinkCondition(delay_ms=20.0, loss=0.01, seed=1)


def _domain() -> int:
    return int(os.environ["ROS_DOMAIN_ID"])  # this session's leased id (the hosts' traffic stays in the namespaces)


@pytest.fixture(scope="module")
def one_host(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("one-host") / "run"
    return out, run_one_host(out, duration_s=DURATION_S, extra=EXTRA)


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory) -> HostsRun:
    return run_over_hosts(tmp_path_factory.mktemp("hosts-clean"), domain_id=_domain(), duration_s=DURATION_S,
                          extra=EXTRA, subnet=1)


@pytest.fixture(scope="module")
def impaired(tmp_path_factory: pytest.TempPathFactory) -> HostsRun:
    return run_over_hosts(tmp_path_factory.mktemp("hosts-impaired"), IMPAIRED, domain_id=_domain(),
                          duration_s=DURATION_S, extra=EXTRA, subnet=2)


def _explain(run: HostsRun) -> str:
    return "\n".join(f"--- {host}\n{run.log(host)}" for host in PARTS)


def _topic_counts(run_dir: Path) -> dict[str, int]:
    return {t.name: t.count for t in read_info(run_dir).topics if t.name not in WALL_CLOCK_TOPICS}


def test_every_host_exits_0_and_nothing_is_lost(clean: HostsRun) -> None:
    assert clean.codes == {host: 0 for host in PARTS}, _explain(clean)
    assert clean.dropped == 0, clean.drops_by_topic


def test_each_host_runs_its_part_only(clean: HostsRun) -> None:
    expected = {"plant": {"plant", "r1"}, "robots": {"r2", "r3"}, "recorder": {"recorder"}}
    for host, names in expected.items():
        manifest = json.loads((clean.run_dir(host) / "manifest.json").read_text())
        assert {p["name"] for p in manifest["processes"]} == names
        assert "--only" in manifest["command"] and PARTS[host] in manifest["command"]
        assert (clean.run_dir(host) / "bag").exists() == (host == "recorder")


def test_the_team_talked_over_the_links(clean: HostsRun) -> None:
    """Each host's processes use its link address only (no loopback, no shared memory across
    hosts): the followers' host sent its commands and estimates over its link."""
    for host in PARTS:
        profile = (clean.run_dir(host) / "fastdds_profiles.xml").read_text()
        assert "127.0.0.1" not in profile
        stats = json.loads((clean.run_dir(host) / "run_stats.json").read_text())
        assert f"<interfaceWhiteList><address>{stats['hosts']['address']}</address>" in profile
    # r2 and r3 publish about 20 kB/s of sensors' estimates and commands: far more than discovery
    assert clean.link_bytes["robots"] > 1_000_000, clean.link_bytes


def test_the_bag_holds_what_one_host_records(clean: HostsRun, one_host: tuple[Path, dict]) -> None:
    mcaps = list((clean.run_dir("recorder") / "bag").glob("*.mcap"))
    assert len(mcaps) == 1 and is_complete(mcaps[0])
    assert _topic_counts(clean.run_dir("recorder")) == _topic_counts(one_host[0])


def test_tracking_is_the_same_as_on_one_host(clean: HostsRun, one_host: tuple[Path, dict]) -> None:
    """Lockstep: each period's sensors and commands are the same messages wherever the nodes run."""
    for key in ("position_rms_m", "heading_rms_deg", "max_position_error_m"):
        assert clean.metrics[key] == pytest.approx(one_host[1][key], rel=1e-6, abs=1e-9), key


def test_an_impaired_link_costs_time_not_tracking(impaired: HostsRun, one_host: tuple[Path, dict]) -> None:
    assert impaired.codes == {host: 0 for host in PARTS}, _explain(impaired)
    assert impaired.dropped == 0, impaired.drops_by_topic
    if impaired.relay_counts is not None:  # the userspace link: it did delay and lose frames
        assert impaired.relay_counts["lost"] > 0 and impaired.relay_counts["send_errors"] == 0
    single = one_host[1]
    print(f"\n{impaired.link}: position RMS {impaired.metrics['position_rms_m']} m (one host "
          f"{single['position_rms_m']}), heading RMS {impaired.metrics['heading_rms_deg']} deg (one host "
          f"{single['heading_rms_deg']}), rtf {impaired.metrics['rtf']} (one host {single['rtf']})")
    assert impaired.metrics["position_rms_m"] <= 2.0 * single["position_rms_m"]
    assert impaired.metrics["heading_rms_deg"] <= 2.0 * single["heading_rms_deg"]


def test_no_namespace_is_left(clean: HostsRun, impaired: HostsRun) -> None:
    listed = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True, check=True).stdout
    assert f"rb{os.getpid()}-" not in listed
