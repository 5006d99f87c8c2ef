# The simulated panda cell (Made by make_cell from package://example-robot-data/robots/panda_description/urdf/panda.urdf): controllers as on a real robot's parameter server,
# the gripper's contact region in the TCP frame (closing along [0.0, 1.0, 0.0]), the objects of
# mission.yaml's world, and the controller configurations.
sim:
  rate: 500
  group: panda_arm
  initial_positions: {panda_joint1: 0.0, panda_joint2: -0.785398, panda_joint3: 0.0, panda_joint4: -2.35619, panda_joint5: 0.0,
    panda_joint6: 1.5707, panda_joint7: 0.785398, panda_finger_joint1: 0.03995}
  gripper:
    closing_axis: [0.0, 1.0, 0.0]
    approach_axis: [0.0, 0.0, 1.0]
    depth: 0.022
    reach: [-0.0447, 0.0095]
  world:
    frame: world
    objects: []
  world_model: mission.yaml
  controllers:
    joint_state_controller: {type: joint_state_controller/JointStateController, publish_rate: 125}
    pos_joint_traj_controller:
      type: position_controllers/JointTrajectoryController
      joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
      constraints:
        goal_time: 0.6
        stopped_velocity_tolerance: 0.05
        panda_joint1: {trajectory: 0.2, goal: 0.01}
        panda_joint2: {trajectory: 0.2, goal: 0.01}
        panda_joint3: {trajectory: 0.2, goal: 0.01}
        panda_joint4: {trajectory: 0.2, goal: 0.01}
        panda_joint5: {trajectory: 0.2, goal: 0.01}
        panda_joint6: {trajectory: 0.2, goal: 0.01}
        panda_joint7: {trajectory: 0.2, goal: 0.01}
      stop_trajectory_duration: 0.05
    compliant_traj_controller:
      type: sim_controllers/CompliantTrajectoryController
      joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
      max_velocity: 0.25
      contact_period: 0.01
      constraints: {goal_time: 0.6, stopped_velocity_tolerance: 0.05}
    gripper_controller: {type: position_controllers/GripperActionController, joint: panda_finger_joint1, joint_to_opening: 2.0,
      opening_offset: 0.0, max_speed: 0.4, stall_timeout: 0.05}
  start_controllers: [joint_state_controller, pos_joint_traj_controller, gripper_controller]
  tools: {}
  faults: {}
control_configurations:
- name: gripper
  hidden: true
  components:
  - {hardware_interface: gripper_hw, controller: gripper_controller}
- name: trajectory_tracking
  depends: [gripper]
  components:
  - {hardware_interface: panda_hw, controller: pos_joint_traj_controller}
- name: compliant
  depends: [gripper]
  components:
  - {hardware_interface: panda_hw, controller: compliant_traj_controller}
