<launch>
  <!-- The planning node (shared scene + Locations Manager), robot_state_publisher, optional RViz. -->
  <arg name="cell" default="$(find manipulation_framework)/config/cells/ur10_cell.yaml"
       doc="cell YAML: cell + move_groups sections"/>
  <arg name="world" default="$(find manipulation_framework)/config/worlds/empty.yaml"
       doc="locations and scene objects loaded at start"/>
  <arg name="rviz" default="false" doc="open RViz with config/planning_server.rviz"/>
  <node name="planning_server" pkg="manipulation_framework" type="planning_server" output="screen" required="true">
    <rosparam command="load" file="$(arg cell)"/>
    <rosparam command="load" file="$(arg world)" ns="world"/>
  </node>
  <!-- planning_server sets /robot_description from the cell before it serves -->
  <node name="robot_state_publisher" pkg="robot_state_publisher" type="robot_state_publisher">
    <param name="publish_frequency" value="50"/>
  </node>
  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find manipulation_framework)/config/planning_server.rviz"/>
</launch>
