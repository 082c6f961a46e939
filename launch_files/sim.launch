<launch>
  <!-- Offline: the same stack through the real plc_bridge against a PLC stand-in: plc:=emulator
       (plc_emulator, which integrates the commanded axis rates) or plc:=physics (physics_node,
       the robot in ODE: slip, the caster's swing, impacts and tipping; ground truth in world).
       The drive comes up enabled. rviz:=true opens RViz. -->
  <arg name="params" default="$(find offset_diff_drive)/config/params/moby.yaml"/>
  <arg name="bridge_config" default="$(find offset_diff_drive)/config/bridge.yaml"/>
  <arg name="drive_config" default="$(find offset_diff_drive)/config/drive.yaml"/>
  <arg name="planner_config" default="$(find offset_diff_drive)/config/planner.yaml"/>
  <arg name="plc_port" default="30001"/>
  <arg name="bridge_port" default="30002"/>
  <arg name="plc" default="emulator"/>
  <arg name="emulator_args" default=""/>
  <arg name="physics_config" default="$(find offset_diff_drive)/config/physics.yaml"/>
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
  <arg name="physics_config_path"
       value="$(eval ('' if physics_config[:1] == '/' else env('PWD') + '/') + physics_config)"/>
  <!-- Offline the PLC stand-in and the bridge share a machine that is not real-time: on a VM
       one process can lose its CPU for 100 ms while the other runs on (a CI run latched the
       bridge's feedback fault with a feedback_timeout of 0.1 s). Both link timeouts are
       0.25 s here rather than the robot's 20 ms and 0.1 s, so that a stall of the stand-in
       does not latch TIMEOUT or FAULT. The fault drills read the values in effect as
       plc_bridge prints them (its print-config flag) with these arguments. -->
  <arg name="bridge_args" default="--plc-timeout 0.25 --feedback-timeout 0.25"/>
  <arg name="rviz" default="false"/>
  <!-- The fault drills (tests/e2e) kill the PLC stand-in or the bridge and watch the rest:
       with these false, the launch outlives them. -->
  <arg name="physics_required" default="true"/>
  <arg name="drive_required" default="true"/>
  <arg name="bridge_required" default="true"/>

  <node if="$(eval plc == 'emulator')" pkg="offset_diff_drive" type="plc_emulator"
        name="plc_emulator" output="screen" args="--port $(arg plc_port) $(arg emulator_args)"/>
  <node if="$(eval plc == 'physics')" pkg="offset_diff_drive" type="physics_node"
        name="physics_node" output="screen" required="$(arg physics_required)">
    <rosparam command="load" file="$(arg physics_config_path)"/>
    <param name="params_file" value="$(arg params_path)"/>
    <param name="port" value="$(arg plc_port)"/>
    <param name="bridge_address" value="127.0.0.1"/>
    <param name="bridge_port" value="$(arg bridge_port)"/>
  </node>
  <!-- Any other plc: fail here rather than run without a PLC. -->
  <param if="$(eval plc not in ('emulator', 'physics'))" name="plc_invalid"
         value="$(arg plc_must_be_emulator_or_physics)"/>
  <node pkg="offset_diff_drive" type="plc_bridge" name="plc_bridge" output="screen" required="$(arg bridge_required)"
        args="--config $(arg bridge_config_path) --plc-port $(arg plc_port) --local-port $(arg bridge_port) $(arg bridge_args)"/>
  <include file="$(find offset_diff_drive)/launch_files/stack.launch">
    <arg name="params" value="$(arg params_path)"/>
    <arg name="drive_config" value="$(arg drive_config_path)"/>
    <arg name="planner_config" value="$(arg planner_config_path)"/>
    <arg name="start_enabled" value="true"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="drive_required" value="$(arg drive_required)"/>
  </include>
</launch>
