# The Skills Manager of the ur5 cell (Made by make_cell from package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf): configurations, the gripper (its opening
# = 0.0000 + 2.0000 * tfg_left_finger_joint), execution monitoring.
skills:
  group: manipulator
  default_configuration: trajectory_tracking
  configurations:
    trajectory_tracking: {arm_controller: pos_joint_traj_controller}
    compliant: {arm_controller: compliant_traj_controller, max_velocity: 0.25}
  skill_configurations: {}
  gripper:
    controller: gripper_controller
    joint: tfg_left_finger_joint
    joint_to_opening: 2.0
    opening_offset: 0.0
    closing_axis: [1.0, 0.0, 0.0]
    min_opening: 0.0
    max_opening: 0.085
    default_effort: 50.0
    max_effort: 100.0
  execution: {allowed_execution_duration_scaling: 1.2, allowed_goal_duration_margin: 0.5, allowed_start_tolerance: 0.01,
    allowed_goal_tolerance: 0.01}
