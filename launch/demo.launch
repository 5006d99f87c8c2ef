<launch>
  <!-- The main job of a shipped cell (config/cells/<cell_name>/, default the UR10's): the simulated cell
       (sim_cell.launch), the framework's planning node with its Skills Manager, Action Manager and world
       model (planning_server.launch), and the mission client (run_mission: the mission's steps; report in
       $(arg out)). Every file is an argument of its own, each defaulting to the cell folder's.
       The planning node is respawned when it dies, its world model resumed from world_model_file: the
       cell, which holds the robot's state, stays up. The simulated world holds the mission's objects
       (one truth), and reset_world_model resets both. -->
  <arg name="cell_name" default="ur10" doc="a folder of config/cells/ (ur10, panda, ur5, ...)"/>
  <arg name="cell_dir" default="$(find manipulation_framework)/config/cells/$(arg cell_name)"
       doc="the cell's folder: the defaults of the files below"/>
  <arg name="cell" default="$(arg cell_dir)/cell.yaml" doc="cell YAML: cell + move_groups"/>
  <arg name="sim" default="$(arg cell_dir)/sim.yaml" doc="simulated cell YAML: controllers, world, tools, configurations"/>
  <arg name="world" default="$(arg cell_dir)/world.yaml" doc="locations and scene objects loaded at start"/>
  <arg name="skills" default="$(arg cell_dir)/skills.yaml" doc="skills YAML"/>
  <arg name="actions" default="$(arg cell_dir)/actions.yaml" doc="actions YAML"/>
  <arg name="mission" default="$(arg cell_dir)/mission.yaml"
       doc="mission YAML: its world section is the initial world model (and the simulated objects), its steps the job"/>
  <arg name="rviz" default="false" doc="open RViz"/>
  <arg name="world_model_file"
       default="$(optenv ROS_HOME ~/.ros)/manipulation_framework/$(arg cell_name)_world_model.yaml"
       doc="where the world model is kept across restarts of the planning node (none: not kept)"/>
  <arg name="run_mission" default="true" doc="run the mission, then shut down (false: serve only)"/>
  <arg name="out" default="$(optenv PWD /tmp)/demo_output" doc="where run_mission writes report.json and mission.png"/>
  <include file="$(find manipulation_framework)/launch/sim_cell.launch">
    <arg name="cell" value="$(arg cell)"/>
    <arg name="sim" value="$(arg sim)"/>
    <arg name="world_model" value="$(arg mission)"/>
  </include>
  <include file="$(find manipulation_framework)/launch/planning_server.launch">
    <arg name="cell" value="$(arg cell)"/>
    <arg name="world" value="$(arg world)"/>
    <arg name="skills" value="$(arg skills)"/>
    <arg name="actions" value="$(arg actions)"/>
    <arg name="mission" value="$(arg mission)"/>
    <arg name="world_model_file" value="$(arg world_model_file)"/>
    <arg name="reset_services" value="/sim_cell/reset_world"/>
    <arg name="respawn" value="true"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
  <node if="$(arg run_mission)" name="run_mission" pkg="manipulation_framework" type="run_mission" output="screen"
        required="true" args="--reset --out $(arg out)"/>
</launch>
