<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile of a small team's processes (roboat_bringup.orchestrator.dds_profile_env
     sets FASTRTPS_DEFAULT_PROFILES_FILE to this file for teams up to 12 robots, unless you set it
     yourself). Only the reliable writers' heartbeat period changes, 3 s -> 0.5 s: a process waits
     at exit until its subscribers acknowledged its last samples, and acknowledgements come in
     answer to heartbeats. QoS policies still come from the topic contract. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="roboat_default_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>500000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
