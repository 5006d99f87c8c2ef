# The Action Manager of the ur5 cell (Made by make_cell from package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf): the gripper's properties, the links
# that touch a held object, home. Add custom actions under custom:.
actions:
  group: manipulator
  tool_id: gripper
  configurations: {approach: trajectory_tracking, to: trajectory_tracking, leave: trajectory_tracking}
  gripper_properties:
    open: {action: open}
    close: {action: close, effort: 60.0}
  links:
    link: tfg_base_link_tcp
    touch: [tfg_left_finger, tfg_right_finger]
  home: [-0.295553, -1.427011, 1.4211, 1.576707, 1.570796, -0.295552]
  support: table
