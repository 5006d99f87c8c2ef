<launch>
  <!-- The demo cell: the simulated UR10 (sim_cell.launch) driven by the framework's planning node
       with its Skills Manager (planning_server.launch with skills), the demo world, optional RViz. -->
  <arg name="rviz" default="false" doc="open RViz"/>
  <arg name="cell" default="$(find manipulation_framework)/config/cells/ur10_cell.yaml"/>
  <include file="$(find manipulation_framework)/launch/sim_cell.launch">
    <arg name="cell" value="$(arg cell)"/>
  </include>
  <include file="$(find manipulation_framework)/launch/planning_server.launch">
    <arg name="cell" value="$(arg cell)"/>
    <arg name="world" value="$(find manipulation_framework)/config/worlds/cell_demo.yaml"/>
    <arg name="skills" value="$(find manipulation_framework)/config/skills/ur10_skills.yaml"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
</launch>
