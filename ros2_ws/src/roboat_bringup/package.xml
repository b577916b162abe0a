<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>roboat_bringup</name>
  <version>0.1.0</version>
  <description>Orchestrator (the replacement for ros2 launch), MCAP recorder, scenarios, run report and benchmarks.</description>
  <maintainer email="roboat-dev@example.org">Roboat maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>roboat_model</exec_depend>
  <exec_depend>roboat_runtime</exec_depend>
  <exec_depend>roboat_sim</exec_depend>
  <exec_depend>roboat_estimation</exec_depend>
  <exec_depend>roboat_leader</exec_depend>
  <exec_depend>roboat_follower</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-psutil</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <!-- the mcap writer has no key in rosdistro yet: ros2_ws/rosdep.yaml defines it (pip: mcap) -->
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>

  <!-- not roboat_testbed, which only ./scripts/roboat bench imports: it exec_depends on this package (a cycle) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
