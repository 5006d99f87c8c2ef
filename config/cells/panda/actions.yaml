# The Action Manager of the panda cell (Made by make_cell from package://example-robot-data/robots/panda_description/urdf/panda.urdf): the gripper's properties, the links
# that touch a held object, home. Add custom actions under custom:.
actions:
  group: panda_arm
  tool_id: gripper
  configurations: {approach: trajectory_tracking, to: trajectory_tracking, leave: trajectory_tracking}
  gripper_properties:
    open: {action: open}
    close: {action: close, effort: 60.0}
  links:
    link: panda_hand_tcp
    touch: [panda_leftfinger, panda_rightfinger]
  home: [0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398]
  support: table
