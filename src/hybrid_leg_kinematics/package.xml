<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hybrid_leg_kinematics</name>
  <version>0.1.0</version>
  <description>Kinematics of the wheel-foot hybrid 6-UPUR + 3P parallel-leg walking robot of Tang et al. (Sensors 2024, Section 2): documented geometry, Pinocchio closed-loop model and IK with stroke/workspace limits, tricycle wheel mode with forward odometry, alternating-support stepping gait, and the /cmd_vel to /joint_commands node.</description>
  <maintainer email="iapf@example.org">IAPF maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>iapf_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>builtin_interfaces</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
