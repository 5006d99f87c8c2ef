<launch>
  <!-- The main job: the simulated UR10 cell (sim_cell.launch), the framework's planning node with its
       Skills Manager, Action Manager and world model (planning_server.launch), and the mission client
       (run_mission: every object picked and placed, one screw, home; report in $(arg out)).
       The planning node is respawned when it dies, its world model resumed from world_model_file: the
       cell, which holds the robot's state, stays up. -->
  <arg name="rviz" default="false" doc="open RViz"/>
  <arg name="cell" default="$(find manipulation_framework)/config/cells/ur10/cell.yaml" doc="cell YAML"/>
  <arg name="mission" default="$(find manipulation_framework)/config/cells/ur10/mission.yaml"
       doc="mission YAML: its world section is the initial world model, its steps the job"/>
  <arg name="world_model_file" default="$(optenv ROS_HOME ~/.ros)/manipulation_framework/demo_world_model.yaml"
       doc="where the world model is kept across restarts of the planning node (none: not kept)"/>
  <arg name="run_mission" default="true" doc="run the mission, then shut down (false: serve only)"/>
  <arg name="out" default="$(optenv PWD /tmp)/demo_output" doc="where run_mission writes report.json and mission.png"/>
  <include file="$(find manipulation_framework)/launch/sim_cell.launch">
    <arg name="cell" value="$(arg cell)"/>
  </include>
  <include file="$(find manipulation_framework)/launch/planning_server.launch">
    <arg name="cell" value="$(arg cell)"/>
    <arg name="world" value="$(find manipulation_framework)/config/cells/ur10/world.yaml"/>
    <arg name="skills" value="$(find manipulation_framework)/config/cells/ur10/skills.yaml"/>
    <arg name="actions" value="$(find manipulation_framework)/config/cells/ur10/actions.yaml"/>
    <arg name="mission" value="$(arg mission)"/>
    <arg name="world_model_file" value="$(arg world_model_file)"/>
    <arg name="respawn" value="true"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
  <node if="$(arg run_mission)" name="run_mission" pkg="manipulation_framework" type="run_mission" output="screen"
        required="true" args="--reset --out $(arg out)"/>
</launch>
