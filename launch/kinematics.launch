<launch>
  <!-- The cell (robot, fixtures, tools, move groups) and the FK/IK service node. -->
  <arg name="cell" default="$(find manipulation_framework)/config/cells/ur10/cell.yaml"
       doc="cell YAML: cell + move_groups sections"/>
  <node name="kinematics_server" pkg="manipulation_framework" type="kinematics_server" output="screen" required="true">
    <rosparam command="load" file="$(arg cell)"/>
  </node>
</launch>
