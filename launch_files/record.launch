<launch>
  <!-- Records the stack's topics into $(arg bag).bag for replay.launch. /tf is left out on
       purpose: replay.launch makes the transforms again from odom and joint_states (the same as
       live, without the duplicates a recorded /tf would add to robot_state_publisher's).
       /tf_static is kept: physics_node's world -> odom places the ground truth in replay.
       /markers is left out too unless markers:=true: replay.launch draws them again from
       chassis_state, and they were three quarters of a bag (about 1.2 GB an hour). -->
  <arg name="bag" default="$(env HOME)/offset_diff_drive"/>
  <!-- Paths given relative are the user's, relative to the directory roslaunch was started in
       ($PWD); the nodes run in ROS_HOME, so they get them absolute. -->
  <arg name="bag_path"
       value="$(eval ('' if bag[:1] == '/' else env('PWD') + '/') + bag)"/>
  <arg name="markers" default="false"/>
  <arg name="markers_topic"
       value="$(eval '/markers' if str(markers).lower() in ('true', '1') else '')"/>
  <arg name="extra_topics" default=""/>
  <node pkg="rosbag" type="record" name="record" output="screen"
        args="-O $(arg bag_path) /odom /joint_states /chassis_state $(arg markers_topic)
              /cmd_vel /setpoint /planned_path /planner_node/status /move_base_simple/goal /path /diagnostics
              /move_base/goal /move_base/result /move_base/cancel
              /ground_truth/odom /tf_static $(arg extra_topics)"/>
</launch>
