<launch>
  <!-- MoveIt's move_group, served by our planning node under that name, for a robot brought by a MoveIt
       config package (the Setup Assistant's layout): its planning_context.launch puts robot_description,
       robot_description_semantic, robot_description_kinematics and robot_description_planning on the
       parameter server; ompl_planning.yaml and the controllers file go into the node's namespace, as
       MoveIt's own move_group.launch puts them. No file of ours is read for the robot.
       roslaunch manipulation_framework move_group.launch moveit_config:=ur3_moveit_config -->
  <arg name="moveit_config" doc="the robot's MoveIt config package (on ROS_PACKAGE_PATH), e.g. ur3_moveit_config"/>
  <arg name="config_dir" default="$(eval find(arg('moveit_config')))" doc="the package's folder (found by name)"/>
  <arg name="controllers" default="$(arg config_dir)/config/simple_moveit_controllers.yaml"
       doc="the MoveIt controllers file (controller_list): FollowJointTrajectory and GripperCommand controllers"/>
  <arg name="sim" default="true" doc="start our simulated cell for the robot, serving the controllers file's actions (false: a real driver serves them)"/>
  <arg name="load_robot_description" default="true" doc="load the package's URDF as robot_description (false: it is set already)"/>
  <arg name="acm_samples" default="2000" doc="random states the ACM is sampled from, besides the SRDF's disabled pairs"/>
  <arg name="world_model_file" default="none" doc="where objects users add are kept across restarts (none: not kept)"/>
  <arg name="rviz" default="false" doc="open RViz with config/planning_server.rviz"/>

  <include file="$(arg config_dir)/launch/planning_context.launch">
    <arg name="load_robot_description" value="$(arg load_robot_description)"/>
  </include>

  <node if="$(arg sim)" name="sim_cell" pkg="manipulation_framework" type="sim_cell" output="screen" required="true"
        clear_params="true">
    <rosparam command="load" file="$(arg controllers)"/>
  </node>

  <node name="move_group" pkg="manipulation_framework" type="planning_server" output="screen" required="true"
        clear_params="true">
    <rosparam command="load" file="$(arg config_dir)/config/ompl_planning.yaml"/>
    <rosparam command="load" file="$(arg controllers)"/>
    <param name="acm_samples" value="$(arg acm_samples)"/>
    <param name="world_model_file" value="$(eval '' if world_model_file == 'none' else world_model_file)"/>
  </node>

  <node name="robot_state_publisher" pkg="robot_state_publisher" type="robot_state_publisher">
    <param name="publish_frequency" value="50"/>
  </node>
  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find manipulation_framework)/config/planning_server.rviz"/>
</launch>
