# The simulated two-arm cell: each arm's controllers (prefixed), its gripper's contact region, the objects
# of mission.yaml's world, and one list of controller configurations per arm (one configuration
# manager each: the arms switch independently). Written by hand from config/cells/ur5/sim.yaml.
sim:
  rate: 500
  initial_positions: {left_shoulder_pan_joint: -0.295553, left_shoulder_lift_joint: -1.427011, left_elbow_joint: 1.4211,
    left_wrist_1_joint: 1.576707, left_wrist_2_joint: 1.570796, left_wrist_3_joint: -0.295552, left_tfg_left_finger_joint: 0.0425,
    left_tfg_right_finger_joint: 0.0425, right_shoulder_pan_joint: -0.295553, right_shoulder_lift_joint: -1.427011,
    right_elbow_joint: 1.4211, right_wrist_1_joint: 1.576707, right_wrist_2_joint: 1.570796, right_wrist_3_joint: -0.295552,
    right_tfg_left_finger_joint: 0.0425, right_tfg_right_finger_joint: 0.0425}
  grippers:
    left_gripper_controller:
      group: left_arm
      closing_axis: [1.0, 0.0, 0.0]
      approach_axis: [0.0, 0.0, 1.0]
      depth: 0.03
      reach: [-0.04, 0.02]
    right_gripper_controller:
      group: right_arm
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
    left_pos_joint_traj_controller:
      type: position_controllers/JointTrajectoryController
      joints: [left_shoulder_pan_joint, left_shoulder_lift_joint, left_elbow_joint, left_wrist_1_joint, left_wrist_2_joint,
        left_wrist_3_joint]
      constraints:
        goal_time: 0.6
        stopped_velocity_tolerance: 0.05
        left_shoulder_pan_joint: {trajectory: 0.2, goal: 0.01}
        left_shoulder_lift_joint: {trajectory: 0.2, goal: 0.01}
        left_elbow_joint: {trajectory: 0.2, goal: 0.01}
        left_wrist_1_joint: {trajectory: 0.2, goal: 0.01}
        left_wrist_2_joint: {trajectory: 0.2, goal: 0.01}
        left_wrist_3_joint: {trajectory: 0.2, goal: 0.01}
      stop_trajectory_duration: 0.05
    left_compliant_traj_controller:
      type: sim_controllers/CompliantTrajectoryController
      joints: [left_shoulder_pan_joint, left_shoulder_lift_joint, left_elbow_joint, left_wrist_1_joint, left_wrist_2_joint,
        left_wrist_3_joint]
      max_velocity: 0.25
      contact_period: 0.01
      constraints: {goal_time: 0.6, stopped_velocity_tolerance: 0.05}
    left_gripper_controller:
      type: position_controllers/GripperActionController
      joints: [left_tfg_left_finger_joint, left_tfg_right_finger_joint]
      joint_to_opening: 2.0
      opening_offset: 0.0
      max_speed: 0.2
      stall_timeout: 0.05
    right_pos_joint_traj_controller:
      type: position_controllers/JointTrajectoryController
      joints: [right_shoulder_pan_joint, right_shoulder_lift_joint, right_elbow_joint, right_wrist_1_joint, right_wrist_2_joint,
        right_wrist_3_joint]
      constraints:
        goal_time: 0.6
        stopped_velocity_tolerance: 0.05
        right_shoulder_pan_joint: {trajectory: 0.2, goal: 0.01}
        right_shoulder_lift_joint: {trajectory: 0.2, goal: 0.01}
        right_elbow_joint: {trajectory: 0.2, goal: 0.01}
        right_wrist_1_joint: {trajectory: 0.2, goal: 0.01}
        right_wrist_2_joint: {trajectory: 0.2, goal: 0.01}
        right_wrist_3_joint: {trajectory: 0.2, goal: 0.01}
      stop_trajectory_duration: 0.05
    right_compliant_traj_controller:
      type: sim_controllers/CompliantTrajectoryController
      joints: [right_shoulder_pan_joint, right_shoulder_lift_joint, right_elbow_joint, right_wrist_1_joint, right_wrist_2_joint,
        right_wrist_3_joint]
      max_velocity: 0.25
      contact_period: 0.01
      constraints: {goal_time: 0.6, stopped_velocity_tolerance: 0.05}
    right_gripper_controller:
      type: position_controllers/GripperActionController
      joints: [right_tfg_left_finger_joint, right_tfg_right_finger_joint]
      joint_to_opening: 2.0
      opening_offset: 0.0
      max_speed: 0.2
      stall_timeout: 0.05
  start_controllers: [joint_state_controller, left_pos_joint_traj_controller, left_gripper_controller, right_pos_joint_traj_controller,
    right_gripper_controller]
  tools: {}
  faults: {}
control_configurations:
  left_arm:
  - name: gripper
    hidden: true
    components:
    - {hardware_interface: left_gripper_hw, controller: left_gripper_controller}
  - name: trajectory_tracking
    depends: [gripper]
    components:
    - {hardware_interface: left_ur5_hw, controller: left_pos_joint_traj_controller}
  - name: compliant
    depends: [gripper]
    components:
    - {hardware_interface: left_ur5_hw, controller: left_compliant_traj_controller}
  right_arm:
  - name: gripper
    hidden: true
    components:
    - {hardware_interface: right_gripper_hw, controller: right_gripper_controller}
  - name: trajectory_tracking
    depends: [gripper]
    components:
    - {hardware_interface: right_ur5_hw, controller: right_pos_joint_traj_controller}
  - name: compliant
    depends: [gripper]
    components:
    - {hardware_interface: right_ur5_hw, controller: right_compliant_traj_controller}
