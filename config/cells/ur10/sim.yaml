# The simulated UR10 cell (sim_cell node): the robot and driver side of config/cells/ur10/cell.yaml.
# Controllers are declared as on a real robot's parameter server; start_controllers is what a
# spawner starts at launch. control_configurations is read by the configuration manager.
sim:
  rate: 500                 # Hz of the control loop (joints integrated, controllers updated)
  group: manipulator        # the move group whose end link (gripper_tcp) carries the gripper
  initial_positions: {shoulder_pan_joint: 0.0, shoulder_lift_joint: -1.5708, elbow_joint: 1.5708,
                      wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0,
                      gripper_finger_joint: 0.04}
  # where an object lies between the fingers, in the TCP frame (gripper_tcp): they close along x
  gripper: {closing_axis: [1, 0, 0], approach_axis: [0, 0, 1], depth: 0.03, reach: [-0.07, 0.01]}
  world: sim_world.yaml     # what else the simulated world holds (ground truth), relative to this file
  world_model: mission.yaml # its world section's objects are simulated too (sim_cell's world_model_file overrides)
  controllers:
    joint_state_controller:
      type: joint_state_controller/JointStateController
      publish_rate: 125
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
      max_velocity: 0.25     # rad/s per joint: slower than the trajectory controller
      contact_period: 0.01   # s between contact checks against the simulated world
      constraints:
        goal_time: 0.6
        stopped_velocity_tolerance: 0.05
    gripper_controller:
      type: position_controllers/GripperActionController
      joint: gripper_finger_joint
      max_speed: 0.1          # m/s of the opening
      stall_timeout: 0.05
  start_controllers: [joint_state_controller, pos_joint_traj_controller, gripper_controller]
  tools:
    screwdriver:
      torque_range: [0.0, 10.0]   # N m
      rpm_range: [0.0, 1200.0]
      properties:
        M4: {torque: 2.5, rpm: 300}
        M6: {torque: 6.0, rpm: 200}
  faults: {}                # e.g. {pos_joint_traj_controller: {kind: abort_at, value: 0.5}}

control_configurations:
  - name: gripper
    hidden: true
    components:
      - {hardware_interface: gripper_hw, controller: gripper_controller, description: "the gripper, in every configuration"}
  - name: trajectory_tracking
    depends: [gripper]
    components:
      - {hardware_interface: ur10_hw, controller: pos_joint_traj_controller, description: accurate position tracking}
  - name: compliant
    depends: [gripper]
    components:
      - {hardware_interface: ur10_hw, controller: compliant_traj_controller, description: "slow, stops on contact"}
