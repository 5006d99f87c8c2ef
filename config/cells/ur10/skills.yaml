# The Skills Manager of the UR10 cell: which configuration each skill needs, what moves the arm in
# each configuration (its trajectory controller, and the joint speed it follows: trajectories are
# timed for it), the gripper, and MoveIt-style execution monitoring. Controller and configuration
# names as in config/cells/ur10/sim.yaml, or a real robot's.
skills:
  group: manipulator
  default_configuration: trajectory_tracking      # move_to, move_linear, move_joints run under it
  configurations:
    trajectory_tracking: {arm_controller: pos_joint_traj_controller}
    compliant: {arm_controller: compliant_traj_controller, max_velocity: 0.25}
  skill_configurations: {}                          # e.g. {move_linear: compliant}
  gripper: {controller: gripper_controller, min_opening: 0.0, max_opening: 0.14, default_effort: 50.0, max_effort: 140.0}
  execution:
    allowed_execution_duration_scaling: 1.2
    allowed_goal_duration_margin: 0.5
    allowed_start_tolerance: 0.01
    allowed_goal_tolerance: 0.01
