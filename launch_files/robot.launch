<launch>
  <!-- On the robot: plc_bridge to the real PLC and the ROS side. The drive comes up disabled:
       call ~enable (rosservice call /drive_node/enable true) before it moves
       (docs/design.md#compensation-and-strategies). -->
  <arg name="params" default="$(find offset_diff_drive)/config/params/moby.yaml"/>
  <arg name="bridge_config" default="$(find offset_diff_drive)/config/bridge.yaml"/>
  <arg name="drive_config" default="$(find offset_diff_drive)/config/drive.yaml"/>
  <arg name="planner_config" default="$(find offset_diff_drive)/config/planner.yaml"/>
  <arg name="start_enabled" default="false"/>
  <arg name="rviz" default="false"/>
  <!-- Paths given relative are the user's, relative to the directory roslaunch was started in
       ($PWD); the nodes run in ROS_HOME, so they get them absolute. -->
  <arg name="params_path"
       value="$(eval ('' if params[:1] == '/' else env('PWD') + '/') + params)"/>
  <arg name="bridge_config_path"
       value="$(eval ('' if bridge_config[:1] == '/' else env('PWD') + '/') + bridge_config)"/>
  <arg name="drive_config_path"
       value="$(eval ('' if drive_config[:1] == '/' else env('PWD') + '/') + drive_config)"/>
  <arg name="planner_config_path"
       value="$(eval ('' if planner_config[:1] == '/' else env('PWD') + '/') + planner_config)"/>

  <node pkg="offset_diff_drive" type="plc_bridge" name="plc_bridge" output="screen" required="true"
        args="--config $(arg bridge_config_path)"/>
  <include file="$(find offset_diff_drive)/launch_files/stack.launch">
    <arg name="params" value="$(arg params_path)"/>
    <arg name="drive_config" value="$(arg drive_config_path)"/>
    <arg name="planner_config" value="$(arg planner_config_path)"/>
    <arg name="start_enabled" value="$(arg start_enabled)"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
</launch>
