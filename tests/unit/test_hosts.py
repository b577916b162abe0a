"""A team over several hosts: the parts of ``run --only``, the peers, the key file, the profile
across hosts, and the processes each host starts (roboat_bringup.hosts, dds_profile, team)."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from roboat_bringup.dds_profile import profile_xml
from roboat_bringup.hosts import (MAX_PARTICIPANTS_PER_HOST, Network, Parts, parse_parts, plan_hosts, plan_network,
                                  read_key_file, write_key_file)
from roboat_bringup.team import process_specs
from roboat_bringup.team_plan import RunOptions, build_team_plan
from roboat_model.errors import ConfigError
from roboat_runtime import command_auth

NS = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
PEERS = ("10.213.1.1,10.213.1.2", "10.213.1.3")


def local_is(address: str):
    return lambda a: a == address


def test_parts_union_of_repeated_and_comma_lists() -> None:
    parts = parse_parts(("plant,robots:1-1", "robots:3-4"), robots=5)
    assert parts == Parts(plant=True, recorder=False, robots=frozenset({1, 3, 4}))
    assert parse_parts(("recorder",), 3) == Parts(False, True, frozenset())
    assert parse_parts(("robots:2",), 3).robots == frozenset({2})
    assert parse_parts((), 3) is None


@pytest.mark.parametrize("spec, words", [
    ("robots:0-2", "1 <= I <= J <= 3"), ("robots:2-4", "1 <= I <= J <= 3"), ("robots:3-2", "1 <= I <= J"),
    ("robots:a-b", "robots:I-J"), ("boats", "unknown part 'boats'"), (" , ", "empty"),
])
def test_a_bad_part_is_refused_naming_the_field(spec: str, words: str) -> None:
    with pytest.raises(ConfigError) as err:
        parse_parts((spec,), robots=3)
    assert err.value.field == "only" and words in str(err.value)


def test_the_own_address_is_the_peer_this_host_has() -> None:
    assert plan_network(PEERS, local_is("10.213.1.2")) == Network("10.213.1.2", ("10.213.1.1", "10.213.1.2",
                                                                                 "10.213.1.3"))
    assert plan_network((), local_is("10.213.1.2")) is None
    with pytest.raises(ConfigError, match="none of .* is an address of this host"):
        plan_network(PEERS, local_is("192.0.2.9"))
    with pytest.raises(ConfigError, match="one address per host"):
        plan_network(PEERS, lambda a: True)
    for bad in ("127.0.0.1", "239.255.0.1", "0.0.0.0", "boat1"):
        with pytest.raises(ConfigError) as err:
            plan_network((bad,), lambda a: True)
        assert err.value.field == "peers"


def test_a_real_local_address_check_finds_loopback_only_here() -> None:
    from roboat_bringup.hosts import is_local_address

    assert is_local_address("127.0.0.1")
    assert not is_local_address("192.0.2.1")  # TEST-NET-1: never on a machine's interface


def test_the_key_file_round_trip_and_its_refusals(tmp_path: Path) -> None:
    path = tmp_path / "run.key"
    write_key_file(path)
    assert os.stat(path).st_mode & 0o777 == 0o600
    key = read_key_file(str(path))
    assert len(key) == command_auth.KEY_BYTES
    with pytest.raises(FileExistsError):
        write_key_file(path)  # never overwritten: the other hosts hold a copy
    os.chmod(path, 0o644)
    with pytest.raises(ConfigError, match="readable by others"):
        read_key_file(str(path))
    bad = tmp_path / "bad.key"
    bad.write_text("abcd\n")
    os.chmod(bad, 0o600)
    with pytest.raises(ConfigError, match="2 bytes, expected 32"):
        read_key_file(str(bad))
    with pytest.raises(ConfigError, match="cannot read"):
        read_key_file(str(tmp_path / "missing.key"))
    empty = tmp_path / "empty.key"
    empty.write_text("\n")
    os.chmod(empty, 0o600)
    with pytest.raises(ConfigError, match="0 bytes, expected 32"):  # not a key of its own per host
        read_key_file(str(empty))


@pytest.mark.parametrize("change, field", [
    ({"peers": ()}, "peers"), ({"domain_id": None}, "domain_id"), ({"key_file": ""}, "key_file"),
    ({"faults": ("kill:2@3",)}, "fault"), ({"only": ("recorder",), "record": False}, "only"),
])
def test_only_needs_peers_a_domain_and_a_key(tmp_path: Path, change: dict, field: str) -> None:
    key = tmp_path / "run.key"
    write_key_file(key)
    args = {"only": ("robots:2-3",), "peers": PEERS, "key_file": str(key), "robots": 3, "domain_id": 42,
            "record": True, "faults": ()} | change
    with pytest.raises(ConfigError) as err:
        plan_hosts(args["only"], args["peers"], args["key_file"], args["robots"], args["domain_id"], args["record"],
                   args["faults"], is_local=local_is("10.213.1.2"))
    assert err.value.field == field


def test_a_host_plan_says_who_starts_and_records(tmp_path: Path) -> None:
    key = tmp_path / "run.key"
    write_key_file(key)
    plan = plan_hosts(("robots:2-3",), PEERS, str(key), 3, 42, True, (), is_local=local_is("10.213.1.2"))
    assert not plan.starts_run and not plan.records and plan.key == read_key_file(str(key))
    whole = plan_hosts((), (), "", 3, None, True, ())
    assert whole.starts_run and whole.records and whole.parts is None and whole.network is None


def test_the_profile_across_hosts_uses_the_link_address_and_static_peers() -> None:
    network = Network("10.213.1.2", ("10.213.1.1", "10.213.1.2", "10.213.1.3"))
    root = ET.fromstring(profile_xml(3, network))
    udp = [d for d in root.iterfind(".//f:transport_descriptor", NS) if d.findtext("f:type", namespaces=NS) == "UDPv4"]
    assert [a.text for a in udp[0].iterfind("f:interfaceWhiteList/f:address", NS)] == ["10.213.1.2"]
    assert udp[0].findtext("f:maxInitialPeersRange", namespaces=NS) == str(MAX_PARTICIPANTS_PER_HOST)
    builtin = root.find(".//f:participant/f:rtps/f:builtin", NS)
    peers = [a.text for a in builtin.iterfind("f:initialPeersList/f:locator/f:udpv4/f:address", NS)]
    assert peers == list(network.peers)
    # a custom metatraffic unicast locator: no multicast discovery
    assert builtin.find("f:metatrafficUnicastLocatorList/f:locator", NS) is not None
    used = [t.text for t in root.iterfind(".//f:userTransports/f:transport_id", NS)]
    assert "roboat_shm" in used and len(used) == 2  # shared memory stays for one host's processes


def test_the_one_host_profile_keeps_loopback_only() -> None:
    text = profile_xml(3)
    root = ET.fromstring(text)
    assert [a.text for a in root.iterfind(".//f:interfaceWhiteList/f:address", NS)] == ["127.0.0.1"]
    assert root.find(".//f:builtin", NS) is None and "initialPeersList" not in text


def test_each_host_starts_the_processes_of_its_parts(tmp_path: Path) -> None:
    plan = build_team_plan(RunOptions(scenario="parallel3"), tmp_path)
    names = lambda parts: [s.name for s in process_specs(plan, tmp_path, parts)]  # noqa: E731
    assert names(None) == ["recorder", "r1", "r2", "r3", "plant"]
    assert names(parse_parts(("plant,robots:1-1",), 3)) == ["r1", "plant"]
    assert names(parse_parts(("robots:2-3",), 3)) == ["r2", "r3"]
    assert names(parse_parts(("recorder",), 3)) == ["recorder"]
    grouped = build_team_plan(RunOptions(scenario="parallel3", robots_per_process=3), tmp_path)
    assert [s.name for s in process_specs(grouped, tmp_path, parse_parts(("robots:2-3",), 3))] == ["robots-2-3"]


def test_keygen_and_drops_on_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    import json

    from roboat_bringup.cli import main

    key = tmp_path / "run.key"
    assert main(["keygen", str(key)]) == 0 and len(read_key_file(str(key))) == command_auth.KEY_BYTES
    assert main(["keygen", str(key)]) == 2  # never over an existing key
    recorder, boat = tmp_path / "recorder", tmp_path / "boat"
    (recorder / "stats").mkdir(parents=True)
    (boat / "stats").mkdir(parents=True)
    (recorder / "stats" / "recorder.received.json").write_text(json.dumps({"/r2/imu": 98, "/clock": 10}))
    (recorder / "stats" / "plant.published.json").write_text(json.dumps({"/clock": 10}))
    (boat / "stats" / "r2.published.json").write_text(json.dumps({"/r2/imu": 100}))
    capsys.readouterr()
    assert main(["drops", str(recorder), str(boat)]) == 0
    assert json.loads(capsys.readouterr().out) == {"messages_dropped": 2, "drops_by_topic": {"/r2/imu": 2}}
    assert main(["drops", str(boat), str(recorder)]) == 2  # the recorder's directory comes first


def test_run_only_without_peers_exits_2_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from roboat_bringup.cli import main

    code = main(["run", "--only", "robots:2-3", "--domain-id", "42", "--out", str(tmp_path / "run"), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "peers" in err[0]
    assert not (tmp_path / "run").exists()  # refused before anything was written


def test_other_hosts_nodes_leaving_before_the_end_ends_the_run() -> None:
    from roboat_bringup.hosts import left_early, remote_nodes

    team = ["/recorder", "/r1/ekf", "/r1/leader", "/r2/ekf", "/r2/follower", "/sim/plant"]
    local = ["/r1/ekf", "/r1/leader", "/sim/plant"]
    up = {"/recorder", "/r1/ekf", "/r1/leader", "/sim/plant", "/r2/ekf", "/orchestrator"}
    assert remote_nodes(team, local, up, listed=True) == ["/recorder", "/r2/ekf"]
    gone = remote_nodes(team, local, up, listed=False)
    assert gone == ["/r2/follower"]  # a local node missing is this host's business, not a remote loss
    assert left_early(gone, 10.0, 30.0, 2.0) and left_early(gone, None, 30.0, 2.0)
    assert not left_early(gone, 28.5, 30.0, 2.0)  # the others' normal stop at the end
    assert not left_early([], 10.0, 30.0, 2.0)
