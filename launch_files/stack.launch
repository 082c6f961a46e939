<launch>
  <!-- The ROS side shared by robot.launch and sim.launch (include it from those): the robot
       description from the parameter set, robot_state_publisher, drive_node, planner_node,
       markers_node and, with rviz:=true, RViz. -->
  <arg name="params"/>
  <arg name="drive_config"/>
  <arg name="planner_config"/>
  <arg name="start_enabled"/>
  <arg name="rviz" default="false"/>
  <!-- Without drive_node nothing drives and nothing reports the robot: the launch ends with it
       (a bad parameter stops it with exit 2). The drills, which kill it on purpose, set false. -->
  <arg name="drive_required" default="true"/>

  <param name="robot_description" command="$(find offset_diff_drive)/scripts/robot_description $(arg params)"/>
  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher"/>

  <node pkg="offset_diff_drive" type="drive_node" name="drive_node" output="screen"
        required="$(arg drive_required)">
    <rosparam command="load" file="$(arg drive_config)"/>
    <param name="params_file" value="$(arg params)"/>
    <param name="start_enabled" value="$(arg start_enabled)"/>
  </node>
  <node pkg="offset_diff_drive" type="planner_node" name="planner_node" output="screen">
    <rosparam command="load" file="$(arg planner_config)"/>
    <param name="params_file" value="$(arg params)"/>
  </node>
  <node pkg="offset_diff_drive" type="markers_node" name="markers_node">
    <rosparam command="load" file="$(arg drive_config)"/>
    <param name="params_file" value="$(arg params)"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find offset_diff_drive)/config/rviz/offset_diff_drive.rviz"/>
</launch>
