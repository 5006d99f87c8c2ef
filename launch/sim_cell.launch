<launch>
  <!-- The simulated cell (the robot and its driver): sim_cell (joints, controller manager,
       control_msgs action servers, gripper, tool) and the cnr-style configuration manager.
       A real robot's bringup replaces this file; nothing else changes. -->
  <arg name="cell" default="$(find manipulation_framework)/config/cells/ur10/cell.yaml"
       doc="cell YAML: the robot model the simulation moves"/>
  <arg name="sim" default="$(find manipulation_framework)/config/cells/ur10/sim.yaml"
       doc="sim YAML: controllers, world, tools, faults; control_configurations"/>
  <arg name="world_model" default="none"
       doc="a mission or world-model file whose world section's objects the simulation holds (none: sim.world_model)"/>
  <node name="sim_cell" pkg="manipulation_framework" type="sim_cell" output="screen" required="true" clear_params="true">
    <rosparam command="load" file="$(arg cell)"/>
    <rosparam command="load" file="$(arg sim)"/>
    <param name="cell_file" value="$(arg cell)"/>
    <param name="sim_file" value="$(arg sim)"/>
    <param name="world_model_file" value="$(eval '' if world_model == 'none' else world_model)"/>
  </node>
  <arg name="initial_configuration" default="trajectory_tracking"
       doc="the controller configuration started at start (before the configuration manager serves)"/>
  <node name="configuration_manager" pkg="manipulation_framework" type="configuration_manager" output="screen"
        required="true" clear_params="true">
    <rosparam command="load" file="$(arg sim)"/>
    <param name="initial_configuration" value="$(arg initial_configuration)"/>
  </node>
</launch>
