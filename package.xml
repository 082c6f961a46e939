<?xml version="1.0"?>
<package format="3">
  <name>offset_diff_drive</name>
  <version>0.1.0</version>
  <description>
    Drives offset-differential omnidirectional robots (MOBY, Otbot, OmniKitty) in their unstable
    pull region: kinematics with the caster, regions, compensation and driving strategies from
    Badia Torres et al., Robotics 2024, 13, 19, with a scenario runner and its tests.
  </description>
  <maintainer email="dev@offset-diff-drive.local">offset_diff_drive developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <depend>nlohmann-json-dev</depend>
  <build_depend>cli11</build_depend>
  <depend>lcm</depend>
  <build_depend>default-jdk</build_depend>

  <test_depend>gtest</test_depend>
  <test_depend>benchmark</test_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <export>
    <build_type>catkin</build_type>
  </export>
</package>
