<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>iapf_bringup</name>
  <version>0.1.0</version>
  <description>Launcher, demo, headless evaluation, MCAP recorder and player, and Rerun traces of the IAPF stack.</description>
  <maintainer email="iapf@example.org">IAPF maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>iapf_common</exec_depend>
  <exec_depend>iapf_planner</exec_depend>
  <exec_depend>sim_world</exec_depend>
  <exec_depend>uwb_lidar_sim</exec_depend>
  <exec_depend>hybrid_leg_kinematics</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-dask</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <!-- PyPI only: mcap, mcap-ros2-support, rerun-sdk (see requirements.txt) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
