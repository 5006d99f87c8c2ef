# The Action Manager of each arm of the two-arm cell (one entry per arm, by move group): its gripper's
# properties, the link a held object hangs from and the links that touch it, home.
actions:
- group: left_arm
  tool_id: gripper
  configurations: {approach: trajectory_tracking, to: trajectory_tracking, leave: trajectory_tracking}
  gripper_properties:
    open: {action: open}
    close: {action: close, effort: 60.0}
  links:
    link: left_tfg_base_link_tcp
    touch: [left_tfg_left_finger, left_tfg_right_finger]
  home: [-0.295553, -1.427011, 1.4211, 1.576707, 1.570796, -0.295552]
  support: table
- group: right_arm
  tool_id: gripper
  configurations: {approach: trajectory_tracking, to: trajectory_tracking, leave: trajectory_tracking}
  gripper_properties:
    open: {action: open}
    close: {action: close, effort: 60.0}
  links:
    link: right_tfg_base_link_tcp
    touch: [right_tfg_left_finger, right_tfg_right_finger]
  home: [-0.295553, -1.427011, 1.4211, 1.576707, 1.570796, -0.295552]
  support: table
