# The Action Manager of the UR10 cell: defaults of pick and place, the gripper's properties, where a
# held object hangs, home, and custom actions (YAML sequences of skills; Python ones by module:Class).
actions:
  group: manipulator
  tool_id: gripper                     # grasps with this tool_name are used by pick
  configurations: {approach: trajectory_tracking, to: trajectory_tracking, leave: trajectory_tracking}
  gripper_properties:                  # property ids of pick / place: the gripper skill's parameters
    open: {action: open}
    close: {action: close, effort: 60.0}
    soft_close: {action: close, effort: 20.0}
  links: {link: gripper_tcp, touch: [gripper_left_finger, gripper_right_finger]}
  home: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
  support: table                       # what objects rest on, where a box or slot names nothing (MoveIt's support surface)
  custom:
    screw:                             # the first paper's screw example
      description: approach, compliant configuration, screwdriver on, press down, off, leave
      parameters: {location: required, property: M4, depth: 0.02}
      steps:
        - {phase: going to the approach, skill: move_to, params: {location: $location, phase: approach}}
        - {phase: switching to compliant, skill: start_configuration, params: {name: compliant}}
        - {phase: screwdriver on, skill: tool, params: {tool_id: screwdriver, action: start, property_id: $property}}
        - {phase: screwing, skill: move_linear, params: {offset: [0.0, 0.0, $depth], configuration: compliant}}
        - {phase: screwdriver off, skill: tool, params: {tool_id: screwdriver, action: stop}}
        - {phase: back to tracking, skill: start_configuration, params: {name: trajectory_tracking}}
        - {phase: leaving, skill: move_to, params: {location: $location, phase: leave}}
