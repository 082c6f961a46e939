<?xml version="1.0"?>
<package format="3">
  <name>offset_diff_drive</name>
  <version>0.2.0</version>
  <description>
    Drives offset-differential omnidirectional robots (MOBY, Otbot, OmniKitty) in their unstable
    pull region: kinematics with the caster, regions, compensation and driving strategies from
    Badia Torres et al., Robotics 2024, 13, 19; a hard real-time UDP bridge to the PLC over LCM;
    and the ROS 1 nodes (drive, planner, markers) with launch files and an RViz view.
  </description>
  <maintainer email="dev@offset-diff-drive.local">offset_diff_drive developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>actionlib</depend>
  <depend>actionlib_msgs</depend>
  <depend>move_base_msgs</depend>
  <depend>rosbag</depend>
  <depend>urdfdom</depend>

  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <depend>nlohmann-json-dev</depend>
  <build_depend>cli11</build_depend>
  <depend>lcm</depend>
  <depend>libode-dev</depend>
  <build_depend>default-jdk</build_depend>

  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>benchmark</test_depend>

  <export>
    <build_type>catkin</build_type>
  </export>
</package>
