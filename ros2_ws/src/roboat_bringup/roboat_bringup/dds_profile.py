"""The Fast DDS profile of a team's processes (pure): written into the run directory as
``fastdds_profiles.xml`` and named by ``FASTRTPS_DEFAULT_PROFILES_FILE``, unless the user set their
own profile file. QoS policies still come from the topic contract; this sets what the contract
cannot (docs/design.md, "The middleware's profile"):

* **The transports**: shared memory with a larger segment and port queue than Fast DDS's defaults
  (512 KiB, 512 messages), and UDPv4 on 127.0.0.1 only (discovery, and every packet stays on this
  machine). With the defaults a 65-robot team loses samples whenever the recorder falls a few
  periods behind: the plant's segment (about 100 KiB of samples a period) and the recorder's port
  (about 475 messages a period) fill, delivery then waits for the reliable protocol's repair, and
  the plant's lockstep times out.
* **The heartbeat** of reliable writers, 0.5 s instead of 3 s, for teams up to
  FAST_HEARTBEAT_MAX_ROBOTS: every process waits at exit until its last samples are acknowledged,
  which happens in answer to a heartbeat, so a small team stops sooner; for a large team the
  heartbeats cost more than they save.
* **Several hosts** (``run --peers``, roboat_bringup.hosts): UDPv4 on this host's own address only,
  in place of 127.0.0.1, with larger socket buffers (UDP_BUFFER_BYTES), and static unicast
  discovery: the initial peers are every host's address (this one's too, for its other
  processes), covering MAX_PARTICIPANTS_PER_HOST participant ids each, and the custom metatraffic
  unicast locator turns multicast discovery off (Fast DDS, "Disabling all multicast traffic").
  Shared memory stays on for the processes of one host.
  The orchestrator pairs it with ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT, so rmw_fastrtps
  leaves this discovery as it is.
"""

from __future__ import annotations

from roboat_bringup.hosts import MAX_PARTICIPANTS_PER_HOST, Network

FASTDDS_PROFILES_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"  # Fast DDS 2.x reads its default XML profile here
PROFILE_FILE = "fastdds_profiles.xml"

SHM_SEGMENT_BYTES = 4 * 1024 * 1024  # per participant (process); 16 MiB measured no better, +190 MB RSS
SHM_PORT_QUEUE_MESSAGES = 4096  # per participant's listening port
# several hosts: the UDP sockets' buffers (the kernel caps them at net.core.rmem_max / wmem_max,
# docs/deployment.md). With the default 208 KiB the recorder's host overflowed 283-680 datagrams in
# a 27 s parallel3 run, which the reliable protocol must resend, and once lost 10 samples
UDP_BUFFER_BYTES = 4 * 1024 * 1024
FAST_HEARTBEAT_MAX_ROBOTS = 12
FAST_HEARTBEAT_NS = 500_000_000

_SHM = f"""      <transport_descriptor>
        <transport_id>roboat_shm</transport_id>
        <type>SHM</type>
        <segment_size>{SHM_SEGMENT_BYTES}</segment_size>
        <port_queue_capacity>{SHM_PORT_QUEUE_MESSAGES}</port_queue_capacity>
      </transport_descriptor>
"""


def _transports(network: Network | None) -> str:
    """The transports and the default participant: this host only, or across hosts (``network``)."""
    udp_id = "roboat_udp_localhost" if network is None else "roboat_udp_hosts"
    address = "127.0.0.1" if network is None else network.address
    peers_range = "" if network is None else (
        f"        <sendBufferSize>{UDP_BUFFER_BYTES}</sendBufferSize>\n"
        f"        <receiveBufferSize>{UDP_BUFFER_BYTES}</receiveBufferSize>\n"
        f"        <maxInitialPeersRange>{MAX_PARTICIPANTS_PER_HOST}</maxInitialPeersRange>\n")
    builtin = "" if network is None else (
        "        <builtin>\n"
        "          <metatrafficUnicastLocatorList><locator/></metatrafficUnicastLocatorList>\n"
        "          <initialPeersList>\n"
        + "".join(f"            <locator><udpv4><address>{peer}</address></udpv4></locator>\n"
                  for peer in network.peers)
        + "          </initialPeersList>\n"
        "        </builtin>\n")
    return ("    <transport_descriptors>\n" + _SHM
            + "      <transport_descriptor>\n"
            f"        <transport_id>{udp_id}</transport_id>\n"
            "        <type>UDPv4</type>\n"
            f"        <interfaceWhiteList><address>{address}</address></interfaceWhiteList>\n"
            + peers_range
            + "      </transport_descriptor>\n"
            "    </transport_descriptors>\n"
            '    <participant profile_name="roboat_participant" is_default_profile="true">\n'
            "      <rtps>\n"
            + builtin
            + "        <userTransports>\n"
            "          <transport_id>roboat_shm</transport_id>\n"
            f"          <transport_id>{udp_id}</transport_id>\n"
            "        </userTransports>\n"
            "        <useBuiltinTransports>false</useBuiltinTransports>\n"
            "      </rtps>\n"
            "    </participant>\n")


_FAST_HEARTBEAT = f"""    <data_writer profile_name="roboat_default_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>{FAST_HEARTBEAT_NS}</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
"""


def profile_xml(robots: int, network: Network | None = None) -> str:
    """The profile of a team of ``robots``: this host only, or across hosts (``network``)."""
    writers = _FAST_HEARTBEAT if robots <= FAST_HEARTBEAT_MAX_ROBOTS else ""
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n'
            f'<!-- written by roboat_bringup.dds_profile for a team of {robots} robots -->\n'
            '<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">\n  <profiles>\n'
            f"{_transports(network)}{writers}  </profiles>\n</dds>\n")
