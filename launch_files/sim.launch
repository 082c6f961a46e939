<launch>
  <!-- Offline: the same stack against plc_emulator (a PLC stand-in that integrates the axes)
       through the real plc_bridge. The drive comes up enabled. rviz:=true opens RViz. -->
  <arg name="params" default="$(find offset_diff_drive)/config/params/moby.yaml"/>
  <arg name="bridge_config" default="$(find offset_diff_drive)/config/bridge.yaml"/>
  <arg name="drive_config" default="$(find offset_diff_drive)/config/drive.yaml"/>
  <arg name="planner_config" default="$(find offset_diff_drive)/config/planner.yaml"/>
  <arg name="plc_port" default="30001"/>
  <arg name="bridge_port" default="30002"/>
  <arg name="emulator_args" default=""/>
  <!-- Offline the PLC stand-in and the bridge share a desktop that is not real-time: a PLC
       timeout of 0.1 s rather than the robot's 20 ms, so that a late frame does not latch
       TIMEOUT. -->
  <arg name="bridge_args" default="--plc-timeout 0.1"/>
  <arg name="rviz" default="false"/>

  <node pkg="offset_diff_drive" type="plc_emulator" name="plc_emulator" output="screen"
        args="--port $(arg plc_port) $(arg emulator_args)"/>
  <node pkg="offset_diff_drive" type="plc_bridge" name="plc_bridge" output="screen" required="true"
        args="--config $(arg bridge_config) --plc-port $(arg plc_port) --local-port $(arg bridge_port) $(arg bridge_args)"/>
  <include file="$(find offset_diff_drive)/launch_files/stack.launch">
    <arg name="params" value="$(arg params)"/>
    <arg name="drive_config" value="$(arg drive_config)"/>
    <arg name="planner_config" value="$(arg planner_config)"/>
    <arg name="start_enabled" value="true"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
</launch>
