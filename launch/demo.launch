<launch>
  <!-- The main job: the simulated UR10 cell (sim_cell.launch), the framework's planning node with its
       Skills Manager, Action Manager and world model (planning_server.launch), and the mission client
       (run_mission: every object picked and placed, one screw, home; report in $(arg out)). -->
  <arg name="rviz" default="false" doc="open RViz"/>
  <arg name="cell" default="$(find manipulation_framework)/config/cells/ur10_cell.yaml"/>
  <arg name="mission" default="$(find manipulation_framework)/config/missions/ur10_mission.yaml"/>
  <arg name="world_model_file" default="" doc="keep the world model there across restarts (empty: not kept)"/>
  <arg name="run_mission" default="true" doc="run the mission, then shut down (false: serve only)"/>
  <arg name="out" default="$(optenv PWD /tmp)/demo_output" doc="where run_mission writes report.json and mission.png"/>
  <include file="$(find manipulation_framework)/launch/sim_cell.launch">
    <arg name="cell" value="$(arg cell)"/>
  </include>
  <include file="$(find manipulation_framework)/launch/planning_server.launch">
    <arg name="cell" value="$(arg cell)"/>
    <arg name="world" value="$(find manipulation_framework)/config/worlds/cell_demo.yaml"/>
    <arg name="skills" value="$(find manipulation_framework)/config/skills/ur10_skills.yaml"/>
    <arg name="actions" value="$(find manipulation_framework)/config/actions/ur10_actions.yaml"/>
    <arg name="mission" value="$(arg mission)"/>
    <arg name="world_model_file" value="$(arg world_model_file)"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
  <node if="$(arg run_mission)" name="run_mission" pkg="manipulation_framework" type="run_mission" output="screen"
        required="true" args="--reset --out $(arg out)"/>
</launch>
