# The Skills Manager of each arm of the two-arm cell (one entry per arm, by move group): its
# configurations (names of its own configuration manager), its gripper, execution monitoring.
skills:
- group: left_arm
  default_configuration: trajectory_tracking
  configurations:
    trajectory_tracking: {arm_controller: left_pos_joint_traj_controller}
    compliant: {arm_controller: left_compliant_traj_controller, max_velocity: 0.25}
  skill_configurations: {}
  gripper:
    controller: left_gripper_controller
    joint: left_tfg_left_finger_joint
    joint_to_opening: 2.0
    opening_offset: 0.0
    closing_axis: [1.0, 0.0, 0.0]
    min_opening: 0.0
    max_opening: 0.085
    default_effort: 50.0
    max_effort: 100.0
  execution: {allowed_execution_duration_scaling: 1.2, allowed_goal_duration_margin: 0.5, allowed_start_tolerance: 0.01,
    allowed_goal_tolerance: 0.01}
- group: right_arm
  default_configuration: trajectory_tracking
  configurations:
    trajectory_tracking: {arm_controller: right_pos_joint_traj_controller}
    compliant: {arm_controller: right_compliant_traj_controller, max_velocity: 0.25}
  skill_configurations: {}
  gripper:
    controller: right_gripper_controller
    joint: right_tfg_left_finger_joint
    joint_to_opening: 2.0
    opening_offset: 0.0
    closing_axis: [1.0, 0.0, 0.0]
    min_opening: 0.0
    max_opening: 0.085
    default_effort: 50.0
    max_effort: 100.0
  execution: {allowed_execution_duration_scaling: 1.2, allowed_goal_duration_margin: 0.5, allowed_start_tolerance: 0.01,
    allowed_goal_tolerance: 0.01}
