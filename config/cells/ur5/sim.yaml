# The simulated ur5 cell (Made by make_cell from package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf): controllers as on a real robot's parameter server,
# the gripper's contact region in the TCP frame (closing along [1.0, 0.0, 0.0]), the objects of
# mission.yaml's world, and the controller configurations.
sim:
  rate: 500
  group: manipulator
  initial_positions: {shoulder_pan_joint: -0.295553, shoulder_lift_joint: -1.427011, elbow_joint: 1.4211, wrist_1_joint: 1.576707,
    wrist_2_joint: 1.570796, wrist_3_joint: -0.295552, tfg_left_finger_joint: 0.0425, tfg_right_finger_joint: 0.0425}
  gripper:
    closing_axis: [1.0, 0.0, 0.0]
    approach_axis: [0.0, 0.0, 1.0]
    depth: 0.03
    reach: [-0.04, 0.02]
  world:
    frame: world
    objects: []
  world_model: mission.yaml
  controllers:
    joint_state_controller: {type: joint_state_controller/JointStateController, publish_rate: 125}
    pos_joint_traj_controller:
      type: position_controllers/JointTrajectoryController
      joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
      constraints:
        goal_time: 0.6
        stopped_velocity_tolerance: 0.05
        shoulder_pan_joint: {trajectory: 0.2, goal: 0.01}
        shoulder_lift_joint: {trajectory: 0.2, goal: 0.01}
        elbow_joint: {trajectory: 0.2, goal: 0.01}
        wrist_1_joint: {trajectory: 0.2, goal: 0.01}
        wrist_2_joint: {trajectory: 0.2, goal: 0.01}
        wrist_3_joint: {trajectory: 0.2, goal: 0.01}
      stop_trajectory_duration: 0.05
    compliant_traj_controller:
      type: sim_controllers/CompliantTrajectoryController
      joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
      max_velocity: 0.25
      contact_period: 0.01
      constraints: {goal_time: 0.6, stopped_velocity_tolerance: 0.05}
    gripper_controller:
      type: position_controllers/GripperActionController
      joints: [tfg_left_finger_joint, tfg_right_finger_joint]
      joint_to_opening: 2.0
      opening_offset: 0.0
      max_speed: 0.2
      stall_timeout: 0.05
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
  - {hardware_interface: ur5_hw, controller: pos_joint_traj_controller}
- name: compliant
  depends: [gripper]
  components:
  - {hardware_interface: ur5_hw, controller: compliant_traj_controller}
