<launch>
  <!-- The planning node (shared scene + Locations Manager; with skills and actions, the Skills Manager and
       the Action Manager over the robot's interfaces), robot_state_publisher, optional RViz. -->
  <arg name="cell" default="$(find manipulation_framework)/config/cells/ur10/cell.yaml"
       doc="cell YAML: cell + move_groups sections"/>
  <arg name="world" default="$(find manipulation_framework)/config/worlds/empty.yaml"
       doc="locations and scene objects loaded at start"/>
  <arg name="skills" default="none" doc="skills YAML (config/cells/*/skills.yaml): serve ~run_skill on the robot (none: plan only)"/>
  <arg name="actions" default="none" doc="actions YAML (config/cells/*/actions.yaml): serve pick, place, go_to, execute_action and the world model (needs skills; none: not served)"/>
  <arg name="mission" default="none" doc="mission YAML (config/cells/*/mission.yaml): its world section is the initial world model, its steps are checked at start (none: no mission)"/>
  <arg name="world_model_file" default="none" doc="where the world model and what users added are kept across restarts (none: not kept)"/>
  <arg name="discard_damaged_world_model" default="false" doc="a damaged world_model_file is set aside and the initial world used (false: the node refuses to start, the file untouched)"/>
  <arg name="reset_services" default="none" doc="std_srvs/Trigger services ~reset_world_model calls first, apart by spaces (the simulated cell's /sim_cell/reset_world; none: no other)"/>
  <arg name="queue_goals" default="false" doc="a goal for a busy arm waits its turn (false: refused at once with BUSY)"/>
  <arg name="pipeline" default="none" doc="pipeline YAML (config/cells/*/pipeline.yaml): serve ~manipulator/plan_and_move and ~reload_pipeline (none: not served)"/>
  <arg name="respawn" default="false" doc="restart the node when it dies, its world model resumed from world_model_file (false: it is required: the launch ends with it)"/>
  <arg name="rviz" default="false"
       doc="open RViz with config/planning_server.rviz (Debian package rviz, in config/apt-packages.txt: make setup installs it)"/>
  <!-- The composed cell URDF, set before any node starts (as xacro would): robot_state_publisher
       reads it once at start. planning_server composes the same text and sets it again. -->
  <param name="robot_description" command="rosrun manipulation_framework cell_urdf '$(arg cell)'"/>
  <!-- clear_params: nothing an earlier launch left under /planning_server/ is reused -->
  <node name="planning_server" pkg="manipulation_framework" type="planning_server" output="screen"
        required="$(eval not respawn)" respawn="$(arg respawn)" respawn_delay="2" clear_params="true">
    <rosparam command="load" file="$(arg cell)"/>
    <rosparam command="load" file="$(arg world)" ns="world"/>
    <param name="cell_file" value="$(arg cell)"/>
    <param name="world_file" value="$(arg world)"/>
    <rosparam if="$(eval skills not in ('', 'none'))" command="load" file="$(arg skills)"/>
    <param if="$(eval skills not in ('', 'none'))" name="skills_file" value="$(arg skills)"/>
    <rosparam if="$(eval actions not in ('', 'none'))" command="load" file="$(arg actions)"/>
    <param if="$(eval actions not in ('', 'none'))" name="actions_file" value="$(arg actions)"/>
    <rosparam if="$(eval mission not in ('', 'none'))" command="load" file="$(arg mission)" ns="mission"/>
    <param if="$(eval mission not in ('', 'none'))" name="mission_file" value="$(arg mission)"/>
    <param name="world_model_file" value="$(eval '' if world_model_file == 'none' else world_model_file)"/>
    <param name="discard_damaged_world_model" value="$(arg discard_damaged_world_model)"/>
    <param name="queue_goals" value="$(arg queue_goals)"/>
    <param name="reset_services" value="$(eval '' if reset_services == 'none' else reset_services)"/>
    <param if="$(eval pipeline not in ('', 'none'))" name="pipeline_file" value="$(arg pipeline)"/>
  </node>
  <node name="robot_state_publisher" pkg="robot_state_publisher" type="robot_state_publisher">
    <param name="publish_frequency" value="50"/>
  </node>
  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find manipulation_framework)/config/planning_server.rviz"/>
</launch>
