# The ur5 cell: Made by make_cell from package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf.
# The robot stands on a table (top at z = 0); its move group 'manipulator' ends at the tool
# centre point 'tfg_base_link_tcp'. Home: zero (within the limits) collides; the tool pointing down over the table, nearest it.
cell:
  name: ur5
  world_link: world
  fixtures:
  - name: table
    parent: world
    xyz: [0.225, 0.0, -0.02]
    box: [1.8, 1.8, 0.04]
  robot: {urdf: 'package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf', parent: world}
  tools:
  - {urdf: 'package://manipulation_framework/config/tools/two_finger_gripper.urdf', parent: tool0}
  - urdf: tcp.urdf
    parent: tfg_base_link
    xyz: [0.0, 0.0, 0.13]
    rpy: [0.0, 0.0, 1.570796]
move_groups:
  manipulator:
    base_link: base_link
    tip_link: wrist_3_link
    tool_link: tfg_base_link_tcp
    preferred_configuration: [-0.295553, -1.427011, 1.4211, 1.576707, 1.570796, -0.295552]
    ik_solver: auto
    ik_timeout: 0.005
    max_ik_solutions: 8
