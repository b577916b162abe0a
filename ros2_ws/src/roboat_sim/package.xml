<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>roboat_sim</name>
  <version>0.1.0</version>
  <description>Plant node: integrates the floating structure and serves every module's IMU and LiDAR odometry (the hardware contract of roboat_model.contract).</description>
  <maintainer email="roboat-dev@example.org">Roboat maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>roboat_model</exec_depend>
  <exec_depend>roboat_runtime</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
