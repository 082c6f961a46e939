<launch>
  <!-- Replays a bag of record.launch with sim time: robot_state_publisher, markers_node (which
       also makes odom -> base_link from odom) and RViz show it as they showed it live. The
       bag's own /markers are played on /markers_recorded, for comparison. -->
  <arg name="bag"/>
  <arg name="params" default="$(find offset_diff_drive)/config/params/moby.yaml"/>
  <arg name="drive_config" default="$(find offset_diff_drive)/config/drive.yaml"/>
  <!-- Paths given relative are the user's, relative to the directory roslaunch was started in
       ($PWD); the nodes run in ROS_HOME, so they get them absolute. -->
  <arg name="bag_path"
       value="$(eval ('' if bag[:1] == '/' else env('PWD') + '/') + bag)"/>
  <arg name="params_path"
       value="$(eval ('' if params[:1] == '/' else env('PWD') + '/') + params)"/>
  <arg name="drive_config_path"
       value="$(eval ('' if drive_config[:1] == '/' else env('PWD') + '/') + drive_config)"/>
  <arg name="rate" default="1.0"/>
  <arg name="start" default="0.0"/>
  <arg name="rviz" default="true"/>
  <!-- [s] before playing: time for RViz to come up (tests/e2e's pictures wait longer) -->
  <arg name="delay" default="1"/>

  <param name="use_sim_time" value="true"/>
  <param name="robot_description" command="$(find offset_diff_drive)/scripts/robot_description $(arg params_path)"/>
  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher"/>
  <node pkg="offset_diff_drive" type="markers_node" name="markers_node">
    <rosparam command="load" file="$(arg drive_config_path)"/>
    <param name="params_file" value="$(arg params_path)"/>
    <param name="odom_tf" value="true"/>
  </node>
  <node pkg="rosbag" type="play" name="play" output="screen"
        args="--clock -d $(arg delay) -r $(arg rate) -s $(arg start) $(arg bag_path) /markers:=/markers_recorded"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find offset_diff_drive)/config/rviz/offset_diff_drive.rviz"/>
</launch>
