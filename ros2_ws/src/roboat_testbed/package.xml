<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>roboat_testbed</name>
  <version>0.1.0</version>
  <description>
    Offline simulators and benchmarks of the Roboat team: synthetic sensor data with known truth
    for the EKF, closed loops of the leader's NMPC and of the followers' law, and the parts of
    ./scripts/roboat bench. Used by the tests and the benchmarks only; no node imports it.
  </description>
  <maintainer email="roboat-dev@example.org">Roboat maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>roboat_model</exec_depend>
  <exec_depend>roboat_runtime</exec_depend>
  <exec_depend>roboat_sim</exec_depend>
  <exec_depend>roboat_estimation</exec_depend>
  <exec_depend>roboat_leader</exec_depend>
  <exec_depend>roboat_follower</exec_depend>
  <exec_depend>roboat_bringup</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
