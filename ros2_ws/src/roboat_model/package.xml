<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>roboat_model</name>
  <version>0.1.0</version>
  <description>
    Shared core of the Roboat team: module parameters, the module and structure models (numpy and
    CasADi from one definition), layouts, thrust allocation, integrators and trajectories. No ROS: the
    runtime lives in roboat_runtime.
  </description>
  <maintainer email="roboat-dev@example.org">Roboat maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>casadi-pip</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
