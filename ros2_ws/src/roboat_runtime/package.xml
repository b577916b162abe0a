<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>roboat_runtime</name>
  <version>0.1.0</version>
  <description>
    The ROS runtime every Roboat node shares: the topic contract as data, declarative parameters
    (specs, validation, descriptors), the node base with counted publishers, the process runner
    (signals, clean-up, exit flush), QoS profiles, message conversions, the domain lease and run
    statistics. The vessel model lives apart, in roboat_model.
  </description>
  <maintainer email="roboat-dev@example.org">Roboat maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>roboat_model</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
