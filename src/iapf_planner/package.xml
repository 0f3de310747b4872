<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>iapf_planner</name>
  <version>0.1.0</version>
  <description>Classic APF and improved APF (IAPF) local planner of Tang et al. (Sensors 2024): potential fields, local minimum detection, symmetric dynamic virtual target, scan to points, obstacle tracking, twist control.</description>
  <maintainer email="iapf@example.org">IAPF maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>iapf_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>sim_world</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
