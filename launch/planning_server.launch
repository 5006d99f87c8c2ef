<launch>
  <!-- The planning node (shared scene + Locations Manager), robot_state_publisher, optional RViz. -->
  <arg name="cell" default="$(find manipulation_framework)/config/cells/ur10_cell.yaml"
       doc="cell YAML: cell + move_groups sections"/>
  <arg name="world" default="$(find manipulation_framework)/config/worlds/empty.yaml"
       doc="locations and scene objects loaded at start"/>
  <arg name="skills" default="" doc="skills YAML (config/skills/*.yaml): serve ~run_skill on the robot (empty: plan only)"/>
  <arg name="actions" default="" doc="actions YAML (config/actions/*.yaml): serve pick, place, go_to, execute_action and the world model (needs skills)"/>
  <arg name="mission" default="" doc="mission YAML (config/missions/*.yaml): its world section is the initial world model"/>
  <arg name="world_model_file" default="" doc="where the world model and what users added are kept across restarts (empty: not kept)"/>
  <arg name="pipeline" default="" doc="pipeline YAML (config/pipeline/*.yaml): serve ~manipulator/plan_and_move and ~reload_pipeline (empty: not served)"/>
  <arg name="respawn" default="false" doc="restart the node when it dies (else it is required: the launch ends with it)"/>
  <arg name="rviz" default="false"
       doc="open RViz with config/planning_server.rviz (Debian package rviz, in config/apt-packages.txt: make setup installs it)"/>
  <!-- The composed cell URDF, set before any node starts (as xacro would): robot_state_publisher
       reads it once at start. planning_server composes the same text and sets it again. -->
  <param name="robot_description" command="rosrun manipulation_framework cell_urdf '$(arg cell)'"/>
  <!-- clear_params: nothing an earlier launch left under /planning_server/ is reused -->
  <node name="planning_server" pkg="manipulation_framework" type="planning_server" output="screen"
        required="$(eval not respawn)" respawn="$(arg respawn)"
        clear_params="true">
    <rosparam command="load" file="$(arg cell)"/>
    <rosparam command="load" file="$(arg world)" ns="world"/>
    <param name="cell_file" value="$(arg cell)"/>
    <param name="world_file" value="$(arg world)"/>
    <rosparam if="$(eval skills != '')" command="load" file="$(arg skills)"/>
    <rosparam if="$(eval actions != '')" command="load" file="$(arg actions)"/>
    <rosparam if="$(eval mission != '')" command="load" file="$(arg mission)" ns="mission"/>
    <param name="mission_file" value="$(arg mission)"/>
    <param name="world_model_file" value="$(arg world_model_file)"/>
    <param if="$(eval pipeline != '')" name="pipeline_file" value="$(arg pipeline)"/>
  </node>
  <node name="robot_state_publisher" pkg="robot_state_publisher" type="robot_state_publisher">
    <param name="publish_frequency" value="50"/>
  </node>
  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find manipulation_framework)/config/planning_server.rviz"/>
</launch>
